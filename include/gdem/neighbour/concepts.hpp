// gdem/neighbour/concepts.hpp — the NeighbourStrategy concept and the half pair list.
//
// A neighbour strategy produces a half list (each unordered pair once, Newton's third law applied
// by the force loop) of particle index pairs that may touch. `update` is called once per step
// after the particles moved; it returns true if the list changed (the simulation then carries the
// contact histories over to the new list). `force_rebuild` is set after flips and reordering.
//
// What a strategy yields: every pair with |r_ij| < min(cutoff, R_i + R_j + m) (minimum image),
// m = max(0, cutoff - 2 max_k R_k). The simulation passes cutoff = 2 max_k R_k + the contact law's
// reach beyond contact, so that is every pair that interacts. It may list more: all_pairs,
// linked_cells and verlet_list list every pair within the cutoff (+ skin for the Verlet list, at
// its build); nested_verlet_list lists only the pairs within min(cutoff, R_i + R_j + m) +
// inner_skin at its last refiltering, so a pair closer than the cutoff that does not interact
// need not be listed.
//
// Optional capabilities, each a named concept below: motion_bounded (note_motion), threaded_build
// (set_threads), slot_tracking (previous_slots), restartable (save_state, load_state).
#pragma once

#include "gdem/core/cell.hpp"
#include "gdem/core/pair_list.hpp"
#include "gdem/core/particles.hpp"
#include "gdem/core/state_record.hpp"

#include <concepts>
#include <cstdint>
#include <vector>

namespace gdem {

template <class S>
concept neighbour_strategy = requires(S s, const particles<typename S::scalar_type>& p,
                                      const triclinic_cell<typename S::scalar_type>& c,
                                      typename S::scalar_type cutoff, bool force,
                                      pair_vector& out) {
  typename S::scalar_type;
  { s.update(p, c, cutoff, force, out) } -> std::same_as<bool>;
  { s.rebuild_count() } -> std::convertible_to<std::size_t>;
  { s.skin() } -> std::convertible_to<typename S::scalar_type>;
};

/// A strategy with a displacement criterion that takes a bound on the motion instead of testing
/// every particle: the simulation calls note_motion(ds) before each update with a bound on every
/// particle's reduced displacement since the previous update (not called after flips, reordering
/// or set-up changes).
template <class S>
concept motion_bounded = neighbour_strategy<S> && requires(S s, typename S::scalar_type ds) {
  s.note_motion(ds);
};

/// A strategy that builds with threads: the simulation calls set_threads(run.threads) once; the
/// list must not depend on it.
template <class S>
concept threaded_build = neighbour_strategy<S> && requires(S s, unsigned t) {
  s.set_threads(t);
};

/// A strategy that says where each pair of a rebuilt list was in its previous list:
/// previous_slots() returns null or, for each new pair (same orientation), its index in the
/// previous list (UINT32_MAX for a new pair); the histories then move by slot, not by id.
template <class S>
concept slot_tracking = neighbour_strategy<S> && requires(const S s) {
  { s.previous_slots() } -> std::same_as<const std::vector<std::uint32_t>*>;
};

/// A strategy whose state (its list, the positions and cell of its last build, its counters) a
/// checkpoint keeps exactly: save_state(rec) adds its tables, load_state(rec, N) restores them
/// (throwing the record's parameter_error for a missing or misshapen table), so that the next
/// update decides and lists as the uninterrupted run's would. A strategy without it is rebuilt
/// on a restart (the trajectory then leaves the uninterrupted one).
template <class S>
concept restartable = neighbour_strategy<S> &&
    requires(const S cs, S s, state_record<typename S::scalar_type>& out,
             const state_record<typename S::scalar_type>& in, std::size_t n) {
  cs.save_state(out);
  s.load_state(in, n);
};

} // namespace gdem
