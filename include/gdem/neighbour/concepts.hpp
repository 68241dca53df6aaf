// gdem/neighbour/concepts.hpp — the NeighbourStrategy concept and the half pair list.
//
// A neighbour strategy produces a half list (each unordered pair once, Newton's third law applied
// by the force loop) of particle index pairs that may touch. `update` is called once per step
// after the particles moved; it decides whether to rebuild and returns true if it did (the
// simulation then remaps contact histories by particle id). `force_rebuild` is set after flips and
// reordering. The list must contain every pair with |r_ij| < contact_cutoff (minimum image); it
// may contain more (a Verlet skin). A strategy may also provide `note_motion(ds)`: the simulation
// then calls it before each update with a bound on every particle's reduced displacement since
// the previous update (strategies with a displacement criterion use it to skip their O(N) test).
// A strategy may provide `set_threads(unsigned)`: the simulation passes its thread count, and the
// strategy's output must not depend on it. A strategy may provide `previous_slots()`, returning
// `const std::vector<std::uint32_t>*`: after an update that rebuilt the list, null or, for each
// new pair (same orientation), its index in the previous list (UINT32_MAX for a new pair); the
// simulation then moves contact histories by slot instead of matching particle ids.
#pragma once

#include "gdem/core/cell.hpp"
#include "gdem/core/particles.hpp"

#include <concepts>
#include <cstdint>
#include <vector>

#if defined(_OPENMP)
#include <omp.h>
#endif

namespace gdem {

struct index_pair {
  std::uint32_t i, j;
  friend constexpr bool operator==(index_pair, index_pair) noexcept = default;
};

using pair_vector = std::vector<index_pair>;

namespace detail {
/// True if the pairs' first indices never decrease.
[[nodiscard]] inline bool grouped_by_first(const pair_vector& pairs) noexcept {
  unsigned grouped = 1; // one pass without an early exit (the common answer is yes)
  for (std::size_t k = 1; k < pairs.size(); ++k)
    grouped &= pairs[k - 1].i <= pairs[k].i ? 1u : 0u;
  return grouped != 0;
}

/// True if every pair has i < j.
[[nodiscard]] inline bool rows_ordered(const pair_vector& pairs) noexcept {
  unsigned ordered = 1;
  for (const auto& pr : pairs)
    ordered &= pr.i < pr.j ? 1u : 0u;
  return ordered != 0;
}

/// Group `pairs` by first index (n particles) with a stable counting sort through `scratch`
/// (`fill` is workspace); afterwards row i is pairs[row[i], row[i + 1]). Returns true if the
/// pairs were grouped already (then they are left as they are).
inline bool group_by_first(pair_vector& pairs, std::size_t n, pair_vector& scratch,
                           std::vector<std::size_t>& row, std::vector<std::size_t>& fill) {
  row.assign(n + 1, 0);
  unsigned grouped = 1; // counted and checked in one pass
  std::uint32_t previous = 0;
  for (const auto& pr : pairs) {
    ++row[pr.i + 1];
    grouped &= previous <= pr.i ? 1u : 0u;
    previous = pr.i;
  }
  for (std::size_t i = 0; i < n; ++i)
    row[i + 1] += row[i];
  if (grouped != 0)
    return true;
  scratch.resize(pairs.size());
  fill.assign(row.begin(), row.end() - 1);
  for (const auto& pr : pairs)
    scratch[fill[pr.i]++] = pr;
  pairs.swap(scratch);
  return false;
}

/// out = the items body(k0, k1, o) appends for [k0, k1), over [0, m) in order. With `threads` > 1
/// (OpenMP) each thread appends for a contiguous part of [0, m) into its own vector of `parts`,
/// and the parts are joined in order: the same out for every thread count (and for a team
/// smaller than asked). `parts` is kept by the caller, so that nothing is allocated once grown.
template <class Item, class Body>
void collect_in_order(unsigned threads, std::size_t m, std::vector<std::vector<Item>>& parts,
                      std::vector<Item>& out, Body&& body) {
  out.clear();
#if defined(_OPENMP)
  if (threads > 1) {
    parts.resize(threads);
    for (auto& part : parts)
      part.clear();
    const auto nt = static_cast<int>(threads);
#pragma omp parallel num_threads(nt)
    {
      const auto t = static_cast<std::size_t>(omp_get_thread_num());
      const auto w = static_cast<std::size_t>(omp_get_num_threads());
      // The vectors of `parts` are adjacent: appending to parts[t] in place would write its end
      // pointer to a cache line the other threads write too (false sharing; it made the threads
      // no faster than one). Each thread appends to a vector of its own stack and hands the
      // buffer back.
      std::vector<Item> mine;
      mine.swap(parts[t]);
      body(m * t / w, m * (t + 1) / w, mine);
      mine.swap(parts[t]);
    }
    for (const auto& part : parts)
      out.insert(out.end(), part.begin(), part.end());
    return;
  }
#else
  (void)threads, (void)parts;
#endif
  body(std::size_t(0), m, out);
}
} // namespace detail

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

} // namespace gdem
