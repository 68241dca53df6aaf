// gdem/integrate/simulation.hpp — composes a contact law, an ensemble and a neighbour strategy
// into the time-reversible step of docs/theory.md §4 ("Integrator", LAMMPS FixNH ordering).
//
//   1  half-kick the cell momentum (ensemble) with the current internal stress;
//   2  L from the ensemble; H_new = exp(L dt) H (the step is refused if the cell would collapse);
//   3  S = exp(-(L + [MTK] tr L/(3N) I) dt/2), H_mid = exp(L dt/2) H;
//   4  v' <- S v' + dt/2 f/m;  w += dt/2 t/I;
//   5  s += dt H_mid^-1 v' (wrapped);
//   6  H <- H_new; flip when a tilt passed the threshold;
//   7  forces, torques and contact virial in one fused pass over the pair list (affine term L
//   r_ij); 8  v' <- S (v' + dt/2 f/m);  w += dt/2 t/I  (each particle as soon as its force is
//   complete); 9  internal stress; 10 half-kick the cell momentum.
// With a fixed cell (L = 0) this is velocity Verlet with rotations (NVE).
//
// Internal stress (docs/theory.md §4), compressive positive, symmetrised:
//   sigma_int = (1/V) [ sum_contacts r_ij (x) f_ij + sum_i m_i v'_i (x) v'_i ].
// Errors: invalid parameters throw parameter_error naming the parameter; a step that would leave
// the cell too thin for the neighbour cutoff throws simulation_error *before* changing the state.
//
// The parts of the step live in integrate/detail/: particle_pass (steps 4-5 and 8 over a particle
// range), force_kernel (step 7 over a row range), force_parts (the threads), pair_state (the list
// with its histories), spatial_sort, continuation (what a checkpoint keeps for an exact restart)
// and contact_scan (the sampling and energy passes).
#pragma once

#include "gdem/contact/concepts.hpp"
#include "gdem/contact/history.hpp"
#include "gdem/core/cell.hpp"
#include "gdem/core/linalg.hpp"
#include "gdem/core/pair_list.hpp"
#include "gdem/core/particles.hpp"
#include "gdem/core/state_record.hpp"
#include "gdem/detail/timing.hpp"
#include "gdem/ensemble/concepts.hpp"
#include "gdem/integrate/detail/contact_scan.hpp"
#include "gdem/integrate/detail/continuation.hpp"
#include "gdem/integrate/detail/force_kernel.hpp"
#include "gdem/integrate/detail/force_parts.hpp"
#include "gdem/integrate/detail/pair_state.hpp"
#include "gdem/integrate/detail/particle_pass.hpp"
#include "gdem/integrate/detail/spatial_sort.hpp"
#include "gdem/integrate/step_options.hpp"
#include "gdem/neighbour/concepts.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace gdem {

template <contact_law Law, ensemble Ensemble, neighbour_strategy Neighbour>
requires std::same_as<typename Law::scalar_type, typename Ensemble::scalar_type> &&
    std::same_as<typename Law::scalar_type, typename Neighbour::scalar_type>
class simulation {
public:
  using scalar_type = typename Law::scalar_type;
  using T = scalar_type;
  using law_type = Law;
  using ensemble_type = Ensemble;
  using neighbour_type = Neighbour;

  simulation(particles<T> p, triclinic_cell<T> cell, Law law, Ensemble ens, Neighbour nb,
             step_options<T> opt)
      : p_(std::move(p)), cell_(std::move(cell)), law_(std::move(law)), ens_(std::move(ens)),
        nb_(std::move(nb)), opt_(opt), parts_(opt.threads) {
    validate();
    if constexpr (sized_by_particles<Ensemble>)
      ens_.for_particles(p_);
    if constexpr (threaded_build<Neighbour>)
      nb_.set_threads(opt_.threads);
    sort_.sort_at_next_build(opt_.sort_every);
    for (auto& x : p_.s)
      x = triclinic_cell<T>::wrap(x);
    force_rebuild_ = true;
    forces_of_state();
  }

  simulation(particles<T> p, triclinic_cell<T> cell, Law law, Ensemble ens, Neighbour nb, T dt)
      : simulation(std::move(p), std::move(cell), std::move(law), std::move(ens), std::move(nb),
                   step_options<T>{.dt = dt}) {}

  // ---- stepping ---------------------------------------------------------------------------------
  /// One step, in the order of the list at the top of this file.
  void step() {
    const detail::scoped_timer t_total(timer(&step_timings::total));
    const T dt = opt_.dt, h = T(0.5) * dt;
    const Ensemble ens_before = ens_;
    {
      const detail::scoped_timer t_ens(timer(&step_timings::ensemble));
      ens_.half_kick(context(h, kick_phase::first)); // 1
    }
    act_on_particles(h, kick_phase::first);
    const detail::cell_step<T> cs =
        plan_cell_step(ens_before, dt); // 2-3 (throws before any change)
    kick_drift(cs.drift);               // 4-5
    if (cs.moving)
      move_cell(cs.h_new);              // 6
    forces_and_end_kick(cs.drift.kick); // 7-8
    kinetic_fresh_ = ensemble_uses_stress();
    act_on_particles(h, kick_phase::second);
    {
      const detail::scoped_timer t_ens(timer(&step_timings::ensemble));
      compute_stress();                               // 9
      ens_.half_kick(context(h, kick_phase::second)); // 10
    }
    ++steps_;
    time_ += dt;
  }

  void run(std::uint64_t nsteps) {
    for (std::uint64_t k = 0; k < nsteps; ++k)
      step();
  }

  /// Lattice reduction now (docs/theory.md §3): positions do not move, lists are rebuilt.
  bool flip() {
    const int_mat3 m = cell_.reduce();
    if (m == int_mat3::Identity())
      return false;
    const int_mat3 m_inv = unimodular_inverse(m);
    for (auto& s : p_.s)
      s = triclinic_cell<T>::apply_flip_to_reduced(m_inv, s);
    force_rebuild_ = true;
    motion_noted_ = false;
    ++flips_;
    return true;
  }

  /// Reorder particles (new slot k holds old particle order[k]); histories follow particle ids.
  /// Forces, torques and stress are permuted, not recomputed (a force pass would advance the
  /// tangential springs once more and re-evaluate the damping at end-of-step velocities); the pair
  /// list is remapped to the new slots and rebuilt, histories by id, at the next force pass.
  void reorder(const std::vector<std::size_t>& order) {
    sort_.apply(order, p_, pairs_);
    force_rebuild_ = true;
  }

  /// The active contact histories (tangential springs) by particle id, canonical orientation
  /// (a < b), sorted by (a, b): with state(), cell() and an ensemble's cell momentum, the state a
  /// checkpoint keeps (io/checkpoint.hpp). Empty for a law without history.
  [[nodiscard]] std::vector<id_history<typename Law::history_type>> contact_histories() const {
    std::vector<id_history<typename Law::history_type>> out;
    pairs_.active(p_.id, out);
    return out;
  }

  /// Give the pairs these histories (every other pair: none), as on an approximate restart: the
  /// list is rebuilt (sorted first when spatial sorting is on), the histories matched by particle
  /// id, and forces and stress recomputed without changing the springs (history_dt = 0, as
  /// LAMMPS's setup does); the damping then sees v(t), not the half-step velocities, so the run
  /// agrees with the uninterrupted one to O(gamma dt) (load_continuation is exact). A contact
  /// whose pair is not in the rebuilt list is dropped. Returns the pairs holding an active
  /// history. Throws parameter_error("contact_histories") for ids a >= b, an id above the
  /// largest, or a pair given twice (nothing changed then).
  std::size_t set_contact_histories(const std::vector<id_history<typename Law::history_type>>& h) {
    return detail::continuation<simulation>::give_histories(*this, h);
  }

  /// The exact continuation state (detail::continuation; io/checkpoint.hpp keeps it).
  void save_continuation(state_record<T>& rec) const {
    detail::continuation<simulation>::save(*this, rec);
  }
  /// Continue exactly from saved tables with these particles (saved slot order) and cell: the
  /// next steps are bitwise the saved run's at the same thread count. parameter_error
  /// ("checkpoint") names the table for another law, ensemble, strategy or N.
  void load_continuation(const particles<T>& p, const triclinic_cell<T>& cell,
                         const state_record<T>& rec) {
    detail::continuation<simulation>::load(*this, p, cell, rec);
  }
  /// Whether load_continuation would take these tables for n particles (same law, ensemble,
  /// strategy and N).
  [[nodiscard]] bool continues(const state_record<T>& rec, std::size_t n) const {
    return detail::continuation<simulation>::matches(rec, n);
  }

  /// One fused pass over the pair list: forces, torques, contact virial and contact counts.
  /// `history_dt` is the time over which tangential springs advance (the step; 0 freezes them,
  /// as the Boost.odeint adaptor needs).
  void compute_forces() { compute_forces(opt_.dt); }
  void compute_forces(T history_dt) { compute_forces(history_dt, nullptr); }

  /// One touching pair as seen by a sampling pass (normal from j to i, branch r_ij, F_n).
  using contact_sample = detail::contact_sample<T>;

  /// A cheap pass over the pair list for sampling steps (fabric, coordination): every touching
  /// pair with its normal and normal force, evaluated at the current velocities on copies of the
  /// histories (nothing in the simulation changes).
  void sample_contacts(std::vector<contact_sample>& out) const {
    detail::sample_contacts(law_, p_, cell_, ens_.velocity_gradient(), pairs_.pairs(),
                            pairs_.history(), out);
  }

  // ---- observables ------------------------------------------------------------------------------
  /// Parts of the threaded force pass (0: one thread): the result depends on this number, not
  /// on the thread count.
  [[nodiscard]] std::size_t force_parts() const noexcept { return parts_.count(); }
  /// The threads' current blocks of force parts: thread t starts with the parts
  /// [b[t], b[t + 1]) (empty before the first threaded pass). They follow the share of the
  /// parts each thread has been taking (detail::adapt_blocks): unequal blocks mean unequal
  /// cores. Diagnostics only; the result does not depend on them.
  [[nodiscard]] const std::vector<std::size_t>& force_blocks() const noexcept {
    return parts_.blocks();
  }
  [[nodiscard]] const particles<T>& state() const noexcept { return p_; }
  /// Mutable access for set-up (velocities, ...). Call `refresh()` after changing positions:
  /// it recomputes the list, forces and stress of the state without changing the springs.
  [[nodiscard]] particles<T>& state() noexcept {
    kinetic_fresh_ = false;
    forces_zeroed_ = false;
    torques_zero_ = false;
    return p_;
  }
  void refresh() {
    for (auto& x : p_.s)
      x = triclinic_cell<T>::wrap(x);
    force_rebuild_ = true;
    forces_zeroed_ = false;
    forces_of_state();
  }
  [[nodiscard]] const triclinic_cell<T>& cell() const noexcept { return cell_; }
  /// Make the current cell the reference of the deformation gradient (F = I from now on).
  void reset_deformation_reference() { cell_.reset(cell_.h()); }
  [[nodiscard]] const Law& law() const noexcept { return law_; }
  [[nodiscard]] Ensemble& ensemble() noexcept { return ens_; }
  [[nodiscard]] const Ensemble& ensemble() const noexcept { return ens_; }
  [[nodiscard]] const Neighbour& neighbour() const noexcept { return nb_; }
  [[nodiscard]] const pair_vector& pairs() const noexcept { return pairs_.pairs(); }
  [[nodiscard]] const contact_history<Law>& history() const noexcept { return pairs_.history(); }
  [[nodiscard]] const step_options<T>& options() const noexcept { return opt_; }
  /// Optional wall-time split of the step (off by default; see step_timings).
  void enable_timings(bool on) noexcept { timing_ = on; }
  void reset_timings() noexcept { timings_ = {}; }
  [[nodiscard]] const step_timings& timings() const noexcept { return timings_; }
  [[nodiscard]] T dt() const noexcept { return opt_.dt; }
  [[nodiscard]] T time() const noexcept { return time_; }
  [[nodiscard]] std::uint64_t step_count() const noexcept { return steps_; }
  [[nodiscard]] std::size_t flip_count() const noexcept { return flips_; }
  [[nodiscard]] T contact_cutoff() const noexcept { return cutoff_; }
  /// Touching pairs (overlap > 0) and force-bearing ones (F_n > 0) at the last force evaluation.
  [[nodiscard]] std::size_t contact_count() const noexcept { return contacts_; }
  [[nodiscard]] std::size_t force_bearing_count() const noexcept { return force_bearing_; }
  /// sum over contacts of r_ij (x) f_ij (not divided by V, not symmetrised).
  [[nodiscard]] const mat3<T>& contact_virial() const noexcept { return virial_; }
  /// sum_i m_i v'_i (x) v'_i.
  [[nodiscard]] mat3<T> kinetic_tensor() const {
    mat3<T> k = mat3<T>::Zero();
    for (std::size_t i = 0; i < p_.size(); ++i)
      k.noalias() += p_.mass[i] * p_.v[i] * p_.v[i].transpose();
    return k;
  }
  /// Internal stress at the end of the last step (compressive positive, symmetrised).
  [[nodiscard]] const mat3<T>& stress() const {
    if (!stress_current_) {
      sigma_ = sym<T>(virial_ + kinetic_tensor()) / cell_.volume();
      stress_current_ = true;
    }
    return sigma_;
  }
  [[nodiscard]] T pressure() const { return stress().trace() / T(3); }

  [[nodiscard]] T translational_energy() const {
    T e = 0;
    for (std::size_t i = 0; i < p_.size(); ++i)
      e += T(0.5) * p_.mass[i] * p_.v[i].squaredNorm();
    return e;
  }
  [[nodiscard]] T rotational_energy() const {
    T e = 0;
    for (std::size_t i = 0; i < p_.size(); ++i)
      e += T(0.5) * p_.inertia[i] * p_.w[i].squaredNorm();
    return e;
  }
  /// Elastic energy stored in the contacts (current positions and histories).
  [[nodiscard]] T potential_energy() const {
    return detail::contact_energy(law_, p_, cell_, pairs_.pairs(), pairs_.history());
  }
  /// Total energy of the particles (kinetic + rotational + elastic).
  [[nodiscard]] T energy() const {
    return translational_energy() + rotational_energy() + potential_energy();
  }
  /// Extended energy: particle energy + the ensemble's cell terms (docs/theory.md §4).
  [[nodiscard]] T extended_energy() const { return energy() + ens_.cell_energy(cell_); }
  /// sum_i m_i v'_i.
  [[nodiscard]] vec3<T> momentum() const {
    vec3<T> m = vec3<T>::Zero();
    for (std::size_t i = 0; i < p_.size(); ++i)
      m += p_.mass[i] * p_.v[i];
    return m;
  }
  [[nodiscard]] T solid_volume_fraction() const { return p_.total_solid_volume() / cell_.volume(); }

private:
  friend struct detail::continuation<simulation>;
  using kick_coefficients = detail::kick_coefficients<T>;

  /// Forces, torques and stress of the current state; the springs are exactly those before.
  void forces_of_state() { detail::continuation<simulation>::forces_of_state(*this); }

  /// Steps 2-3 (detail::plan_cell_step); throws simulation_error with the ensemble restored to
  /// `before` (nothing else has changed yet) for a non-finite L or a collapsing cell.
  detail::cell_step<T> plan_cell_step(const Ensemble& before, T dt) {
    const mat3<T> l = ens_.velocity_gradient();
    if (!l.allFinite()) {
      ens_ = before;
      throw simulation_error("non-finite velocity gradient at step " + std::to_string(steps_) +
                             "; the state is left at the last good step");
    }
    const detail::cell_step<T> cs = detail::plan_cell_step(l, cell_, dt, ens_.mtk(), p_.size());
    if (cs.moving && !cell_fits(cs.h_new)) {
      ens_ = before; // nothing changed: the state is the last good one
      std::ostringstream os;
      os << "cell collapse at step " << steps_
         << ": the smallest perpendicular width would fall to "
         << min_width_after_reduction(cs.h_new)
         << ", below 2 (cutoff + skin) = " << T(2) * (cutoff_ + nb_.skin())
         << "; the state is left at the last good step";
      throw simulation_error(os.str());
    }
    return cs;
  }

  /// Steps 4-5 over all particles; f and torque are left zeroed for the force pass.
  void kick_drift(const detail::drift_coefficients<T>& c) {
    kinetic_fresh_ = false; // the kick changes the velocities
    motion_.assign(parts_.particle_slots(p_.size()), T(0));
    const bool exclusive = parts_.threads_share_lines();
    parts_.for_particles(p_.size(), [&](std::size_t i0, std::size_t i1, std::size_t slot) {
      motion_[slot] = detail::kick_drift<Law::needs_spin>(p_, i0, i1, c, exclusive);
    });
    motion_noted_ = true;
    forces_zeroed_ = true;
    if constexpr (!Law::needs_spin)
      if (!torques_zero_) { // untouched by the pass above and by the force pass
        for (auto& x : p_.torque)
          x.setZero();
        torques_zero_ = true;
      }
  }

  /// Step 6: H <- H_new; flip when a tilt passed the threshold.
  void move_cell(const mat3<T>& h_new) {
    cell_.set_h(h_new);
    if (opt_.flips && cell_.needs_flip(opt_.flip_threshold))
      flip();
  }

  /// Steps 7-8. For ensembles that read the stress the kick also sums the kinetic tensor
  /// sum m v' (x) v' (six components per slot of for_particles or force part, reduced in slot
  /// order). The force pass applies it to each particle as soon as its force is complete (one
  /// thread: bitwise the same arithmetic and order as a separate pass, while the particle is
  /// still in cache); otherwise it follows as a separate pass.
  void forces_and_end_kick(const kick_coefficients& kc) {
    if (!compute_forces(opt_.dt, &kc)) {
      kinetic_parts_.assign(6 * parts_.particle_slots(p_.size()), T(0));
      parts_.for_particles(p_.size(), [&](std::size_t i0, std::size_t i1, std::size_t slot) {
        end_kick(i0, i1, kc, &kinetic_parts_[6 * slot]);
      });
    }
  }

  /// The end-of-step half kick of particles [i0, i1) (detail::end_kick).
  void end_kick(std::size_t i0, std::size_t i1, const kick_coefficients& c, T* k) {
    detail::end_kick<Law::needs_spin, ensemble_uses_stress()>(p_, i0, i1, c, k,
                                                              parts_.threads_share_lines());
  }

  /// The force pass; with `kick`, it also applies the end-of-step kick to each particle once its
  /// force is complete and returns true (threads: after their deferred forces; one thread: as
  /// the rows are done, which needs every list pair to have i < j, else it returns false).
  bool compute_forces(T history_dt, const kick_coefficients* kick) {
    {
      const detail::scoped_timer t_nb(timer(&step_timings::neighbour));
      const bool changed = update_pairs();
      if (sort_.due(opt_.sort_every, changed, nb_.rebuild_count())) {
        // Spatial sorting keeps partners close in memory; the list is rebuilt for the new order.
        if (const auto* order = sort_.order(p_, cell_, cutoff_ + nb_.skin()))
          reorder(*order);
        update_pairs();
      }
    }
    const detail::scoped_timer t_forces(timer(&step_timings::forces));
    const std::size_t n = p_.size();
    const bool zeroed = forces_zeroed_;
    forces_zeroed_ = false;
    const int nt = parts_.threads_for(pairs_.pairs().size());
    if (nt > 1 && !parts_.planned())
      plan_parts();
    pairs_.sync_touched();
    if (kick)
      kinetic_parts_.assign(6 * (nt > 1 ? parts_.count() : 1), T(0));
    kernel_.reserve(static_cast<std::size_t>(nt));
    const detail::kernel_view<Law> view = kernel_view();
    vec3<T>* f = p_.f.data();
    vec3<T>* tq = p_.torque.data();
    if (nt <= 1) {
      detail::pair_totals<T> tot;
      const bool fuse = kick != nullptr && pairs_.rows_ordered();
      T* k = kinetic_parts_.data();
      kernel_.run(view, 0, 0, n, f, tq, !zeroed, history_dt, tot, 0, std::size_t(-1), nullptr,
                  [&](std::size_t i0, std::size_t i1) {
                    if (fuse)
                      end_kick(i0, i1, *kick, k);
                  });
      set_totals(tot);
      return fuse;
    }
    set_totals(parts_.run(
        nt, zeroed, pairs_.rows_ordered(), kick != nullptr, f, tq, timing_ ? &timings_ : nullptr,
        [&](std::size_t slot, std::size_t i0, std::size_t i1, std::size_t own1,
            std::vector<detail::deferred_force<T>>* deferred, detail::pair_totals<T>& tot) {
          kernel_.run(view, slot, i0, i1, f, tq, false, history_dt, tot, i0, own1, deferred);
        },
        [&](std::size_t c, std::size_t i0, std::size_t i1) {
          end_kick(i0, i1, *kick, &kinetic_parts_[6 * c]);
        }));
    return kick != nullptr;
  }

  /// The arrays the force kernel reads and writes.
  detail::kernel_view<Law> kernel_view() {
    return {&law_,
            p_.size(),
            p_.s.data(),
            p_.radius.data(),
            p_.v.data(),
            p_.w.data(),
            p_.mass.data(),
            pairs_.pairs().data(),
            pairs_.rows().data(),
            pairs_.history_data(),
            pairs_.touched_data(),
            parts_.part_of(),
            reach_beyond_contact(law_),
            cell_.h(),
            ens_.velocity_gradient()};
  }

  void set_totals(const detail::pair_totals<T>& tot) {
    virial_ = tot.virial;
    contacts_ = tot.touching;
    force_bearing_ = tot.bearing;
  }

  /// Ask the neighbour strategy for the list (histories follow); re-plan the parts when it
  /// changed. Returns true if it changed.
  bool update_pairs() {
    const bool changed =
        pairs_.update(nb_, p_, cell_, cutoff_, force_rebuild_, motion_noted_ ? &motion_ : nullptr,
                      timer(&step_timings::neighbour_lists));
    motion_noted_ = false;
    if (changed)
      plan_parts();
    force_rebuild_ = false;
    return changed;
  }

  void plan_parts() { parts_.plan(pairs_.pairs(), pairs_.rows(), p_.size()); }

  void validate() {
    const std::size_t n = p_.size();
    detail::require(n >= 1, "system.particles", "need at least one particle");
    detail::require(opt_.dt > T(0), "run.dt", "time step must be > 0");
    detail::require(opt_.flip_threshold >= T(0.5) && opt_.flip_threshold < T(1),
                    "run.flip_threshold", "must be in [0.5, 1)");
    for (std::size_t i = 0; i < n; ++i)
      detail::require(p_.mass[i] > T(0), "particle.mass", "must be > 0");
    cutoff_ = T(2) * p_.max_radius();
    if constexpr (reaches_beyond_contact<Law>) {
      detail::require(law_.reach_beyond_contact() >= T(0), "contact.reach",
                      "the reach beyond contact must be >= 0");
      cutoff_ += law_.reach_beyond_contact(); // the neighbour cutoff grows with the law's reach
    }
    cell_.check_cutoff(cutoff_ + nb_.skin(), "neighbour.cutoff");
    check_time_step(law_, p_, opt_.dt, opt_.max_dt_omega);
  }

  [[nodiscard]] T min_width_after_reduction(const mat3<T>& h) const {
    // The cell the next force evaluation will use: reduced only if the step will flip it.
    triclinic_cell<T> trial(h);
    if (opt_.flips && trial.needs_flip(opt_.flip_threshold))
      trial.reduce();
    return trial.min_width();
  }
  [[nodiscard]] bool cell_fits(const mat3<T>& h) const {
    if (!(h.allFinite() && h(0, 0) > T(0) && h(1, 1) > T(0) && h(2, 2) > T(0)))
      return false;
    return min_width_after_reduction(h) > T(2) * (cutoff_ + nb_.skin());
  }

  /// The ensemble reads the internal stress at half kicks (stress_driven): it is kept current.
  static constexpr bool ensemble_uses_stress() { return stress_driven<Ensemble>; }

  /// The barostat's inputs; 2 KE comes from the end-of-step kick's kinetic tensor while the
  /// velocities are unchanged since (mutable state() access or a new kick clears kinetic_fresh_).
  ensemble_context<T> context(T h, kick_phase phase) {
    if constexpr (ensemble_uses_stress())
      kinetic2_ = kinetic_fresh_ ? kinetic_.trace() : T(2) * translational_energy();
    return {cell_, sigma_, kinetic2_, p_.size(), h, phase};
  }

  /// The ensemble's action on the particle momenta (acts_on_particles ensembles only).
  void act_on_particles(T h, kick_phase phase) {
    if constexpr (acts_on_particles<Ensemble>) {
      ens_.act_on_particles(context(h, phase), p_);
      kinetic_fresh_ = false; // the kick's kinetic sums predate the change
    }
  }

  void compute_stress() {
    if constexpr (ensemble_uses_stress()) {
      if (kinetic_fresh_) {
        mat3<T> k = mat3<T>::Zero();
        for (std::size_t q = 0; q + 5 < kinetic_parts_.size(); q += 6) {
          const T* x = &kinetic_parts_[q];
          mat3<T> part;
          part << x[0], x[1], x[2], x[1], x[3], x[4], x[2], x[4], x[5];
          k += part;
        }
        kinetic_ = k;
      } else
        kinetic_ = kinetic_tensor();
      sigma_ = sym<T>(virial_ + kinetic_) / cell_.volume();
      stress_current_ = true;
    } else {
      stress_current_ = false;
    }
  }
  [[nodiscard]] double* timer(double step_timings::*part) noexcept {
    return timing_ ? &(timings_.*part) : nullptr;
  }

  particles<T> p_;
  triclinic_cell<T> cell_;
  Law law_;
  Ensemble ens_;
  Neighbour nb_;
  step_options<T> opt_;
  detail::force_parts<T> parts_;     ///< the threads' parts of the step
  detail::pair_state<Law> pairs_;    ///< the pair list, its histories and touched flags
  detail::force_kernel<Law> kernel_; ///< the force pass and its scratch
  detail::spatial_sort sort_;        ///< when to sort, and the order
  bool force_rebuild_ = true;        ///< the next list update must rebuild
  bool forces_zeroed_ = false;       ///< f and torque were zeroed by step()'s drift pass
  bool torques_zero_ = false; ///< all torques are zero (laws without spin; cleared by state())
  std::vector<T> motion_;     ///< per slot: the largest |ds|^2 of the last drift pass
  bool motion_noted_ = false; ///< motion_ describes all motion since the last list update
  T cutoff_ = 0;
  mat3<T> virial_ = mat3<T>::Zero();
  mutable mat3<T> sigma_ = mat3<T>::Zero();
  mutable bool stress_current_ = false;
  T kinetic2_ = 0;
  mat3<T> kinetic_ = mat3<T>::Zero(); ///< sum m v' (x) v' at the last compute_stress()
  std::vector<T> kinetic_parts_;      ///< per-slot sums of the end-of-step kick
  bool kinetic_fresh_ = false;        ///< kinetic_parts_ match the current velocities
  std::size_t contacts_ = 0, force_bearing_ = 0, flips_ = 0;
  std::uint64_t steps_ = 0;
  T time_ = 0;
  bool timing_ = false;
  step_timings timings_;
};

} // namespace gdem
