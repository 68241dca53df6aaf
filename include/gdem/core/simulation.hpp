// gdem/core/simulation.hpp — composes a contact law, an ensemble and a neighbour strategy into the
// time-reversible step of THEORY.md section 4 ("Integrator", LAMMPS FixNH ordering).
//
//   half-kick the cell momentum (ensemble) with the current internal stress;
//   v' <- exp(-(L + [MTK] tr L/(3N) I) dt/2) v';  v' += dt/2 f/m;  w += dt/2 t/I;
//   s += dt H_mid^-1 v',  H_mid = exp(L dt/2) H;   H <- exp(L dt) H;  flips;  wrap s;
//   forces, torques and contact virial in one fused pass over the pair list (affine term L r_ij);
//   v' += dt/2 f/m;  w += dt/2 t/I;  v' <- exp(...) v';  internal stress;  half-kick the cell.
// The second particle kick runs inside the force pass, on each particle as soon as its force is
// complete (the same arithmetic in the same order as a separate pass).
// With a fixed cell (L = 0) this is velocity Verlet with rotations (NVE).
//
// Internal stress (THEORY.md section 4), compressive positive, symmetrised:
//   sigma_int = (1/V) [ sum_contacts r_ij (x) f_ij + sum_i m_i v'_i (x) v'_i ].
// Errors: invalid parameters throw parameter_error naming the parameter; a step that would leave
// the cell too thin for the neighbour cutoff throws simulation_error *before* changing the state.
#pragma once

#include "gdem/contact/concepts.hpp"
#include "gdem/contact/history.hpp"
#include "gdem/core/cell.hpp"
#include "gdem/core/linalg.hpp"
#include "gdem/core/particles.hpp"
#include "gdem/detail/timing.hpp"
#include "gdem/ensemble/concepts.hpp"
#include "gdem/neighbour/concepts.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <sstream>
#include <type_traits>
#include <utility>
#include <vector>

#if defined(_OPENMP)
#include <omp.h>
#endif

namespace gdem {

/// Integrator settings.
template <scalar T>
struct step_options {
  T dt = T(0);               ///< time step [sqrt(m/kn)]
  T flip_threshold = T(0.6); ///< flip when |tilt| exceeds this fraction of its length
  bool flips = true;         ///< lattice reduction on (keep the cell reduced in unbounded shear)
  T max_dt_omega = T(0.5);   ///< reject dt * omega_max above this (Verlet is unstable at 2)
  unsigned threads = 1; ///< OpenMP threads; results depend on force_parts() (see plan_parts), not
                        ///< on this count while threads <= min(32, n / 625)
  /// Spatially sort particles every this many neighbour-list builds (0: never; builds as the
  /// strategy's rebuild_count() counts them). Sorting changes particle slots (ids stay;
  /// histories follow ids): off by default so slots are stable.
  std::size_t sort_every = 0;
};

/// Throws parameter_error("run.dt") unless dt * omega_max <= max_dt_omega, with omega_max the
/// fastest contact mode of the lightest possible pair (THEORY.md section 1).
template <contact_law Law>
void check_time_step(const Law& law, const particles<typename Law::scalar_type>& p,
                     typename Law::scalar_type dt, typename Law::scalar_type max_dt_omega) {
  using T = typename Law::scalar_type;
  const T omega = law.max_frequency(p.min_mass() / T(2), p.max_radius() / T(2));
  if (!(dt * omega <= max_dt_omega)) {
    std::ostringstream os;
    os << "time step " << dt << " is too large for the fastest contact mode (omega_max = " << omega
       << " for the lightest pair, tangential with rotation); need dt <= " << max_dt_omega / omega
       << " (dt * omega_max <= " << max_dt_omega << ")";
    throw parameter_error("run.dt", os.str());
  }
}

namespace detail {
/// Threads' blocks of force parts (simulation::share_parts): thread t owns the parts
/// [bounds[t], bounds[t + 1]) of `parts`. After a pass in which thread t ran ran[t] parts (its
/// own and those it took from others), move the blocks towards the smoothed shares (share, in
/// parts, updated here): a boundary moves only when its target is at least 0.75 part away (a
/// part flickering between two owners would move its data between caches every pass), and
/// every block keeps at least one part. With bounds not sized for the team, starts from equal
/// blocks. Needs parts >= team >= 1.
inline void adapt_blocks(std::vector<std::size_t>& bounds, std::vector<double>& share,
                         const std::vector<std::size_t>& ran, std::size_t parts) {
  const std::size_t team = ran.size();
  if (bounds.size() != team + 1 || share.size() != team || bounds.back() != parts) {
    bounds.resize(team + 1);
    share.assign(team, double(parts) / double(team));
    for (std::size_t t = 0; t <= team; ++t)
      bounds[t] = parts * t / team;
    return;
  }
  double total = 0;
  for (std::size_t t = 0; t < team; ++t) {
    share[t] = 0.75 * share[t] + 0.25 * double(ran[t]);
    total += share[t];
  }
  if (!(total > 0))
    return;
  double cum = 0;
  for (std::size_t t = 1; t < team; ++t) {
    cum += share[t - 1];
    const double target = double(parts) * cum / total;
    if (std::abs(target - double(bounds[t])) >= 0.75)
      bounds[t] = static_cast<std::size_t>(std::lround(target));
    bounds[t] = std::clamp(bounds[t], bounds[t - 1] + 1, parts - (team - t));
  }
}

/// Particles ahead of the sweep for PREFETCHW.
inline constexpr std::size_t write_ahead = 32;

/// PREFETCHW of the lines holding particles [k, k + 8) of an interleaved x, y, z array.
template <class T>
GDEM_ALWAYS_INLINE void prefetchw_group(const T* a, std::size_t k) noexcept {
  for (std::size_t q = 0; q < 24; q += 64 / sizeof(T)) // 24 values; every line's start or end
    prefetchw(a + 3 * k + q);                          // falls in this group or the next
}

/// body(i) for i in [i0, i1) in order; with `exclusive`, in groups of 8 particles, each preceded
/// by ahead(k) for the group write_ahead particles on (only groups inside [i0, i1)). Without it,
/// the plain loop (so that the one-thread path keeps its code).
template <class Ahead, class Body>
GDEM_ALWAYS_INLINE void sweep(std::size_t i0, std::size_t i1, bool exclusive, Ahead&& ahead,
                              Body&& body) {
  if (!exclusive) {
    for (std::size_t i = i0; i < i1; ++i)
      body(i);
    return;
  }
  for (std::size_t g = i0; g < i1; g += 8) {
    if (g + write_ahead + 8 <= i1)
      ahead(g + write_ahead);
    const std::size_t ge = std::min(g + 8, i1);
    for (std::size_t i = g; i < ge; ++i)
      body(i);
  }
}
} // namespace detail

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
        nb_(std::move(nb)), opt_(opt) {
    validate();
    if constexpr (requires(Neighbour & nb, unsigned t) { nb.set_threads(t); })
      nb_.set_threads(opt_.threads);
    builds_since_sort_ = opt_.sort_every > 0 ? opt_.sort_every - 1 : 0;
    for (auto& x : p_.s)
      x = triclinic_cell<T>::wrap(x);
    force_rebuild_ = true;
    compute_forces();
    compute_stress();
  }

  simulation(particles<T> p, triclinic_cell<T> cell, Law law, Ensemble ens, Neighbour nb, T dt)
      : simulation(std::move(p), std::move(cell), std::move(law), std::move(ens), std::move(nb),
                   step_options<T>{.dt = dt}) {}

  // ---- stepping ---------------------------------------------------------------------------------
  void step() {
    const detail::scoped_timer t_total(timer(&step_timings::total));
    const T dt = opt_.dt, h = T(0.5) * dt;
    const Ensemble ens_before = ens_;
    {
      const detail::scoped_timer t_ens(timer(&step_timings::ensemble));
      ens_.half_kick(context(h));
    }
    const mat3<T> l = ens_.velocity_gradient();
    if (!l.allFinite()) {
      ens_ = ens_before;
      throw simulation_error("non-finite velocity gradient at step " + std::to_string(steps_) +
                             "; the state is left at the last good step");
    }
    const bool moving = !l.isZero(T(0));
    mat3<T> h_new = cell_.h();
    if (moving) {
      h_new = expm<T>(l * dt) * cell_.h();
      h_new(1, 0) = h_new(2, 0) = h_new(2, 1) = T(0);
      if (!cell_fits(h_new)) {
        ens_ = ens_before; // nothing changed: the state is the last good one
        std::ostringstream os;
        os << "cell collapse at step " << steps_
           << ": the smallest perpendicular width would fall to "
           << min_width_after_reduction(h_new)
           << ", below 2 (cutoff + skin) = " << T(2) * (cutoff_ + nb_.skin())
           << "; the state is left at the last good step";
        throw simulation_error(os.str());
      }
    }
    mat3<T> scale = mat3<T>::Identity();
    if (moving) {
      mat3<T> a = l;
      if (ens_.mtk())
        a.diagonal().array() += l.trace() / T(3 * p_.size());
      scale = expm<T>(-a * h);
    }
    const mat3<T> hmid_inv =
        moving ? mat3<T>((expm<T>(l * h) * cell_.h()).inverse()) : cell_.h_inv();
    // Kick, drift and wrap in one pass.
    const T s00 = scale(0, 0), s01 = scale(0, 1), s02 = scale(0, 2), s11 = scale(1, 1),
            s12 = scale(1, 2), s22 = scale(2, 2);
    const T g00 = dt * hmid_inv(0, 0), g01 = dt * hmid_inv(0, 1), g02 = dt * hmid_inv(0, 2),
            g11 = dt * hmid_inv(1, 1), g12 = dt * hmid_inv(1, 2), g22 = dt * hmid_inv(2, 2);
    kinetic_fresh_ = false; // the kick below changes the velocities
    motion_.assign(particle_slots(), T(0));
    const bool exclusive = threads_share_lines();
    for_particles([&](std::size_t i0, std::size_t i1, std::size_t thread) {
      T ds2max = 0; // the largest reduced step, for the neighbour strategy's rebuild test
      T* v = p_.v.data()->data();
      T* w = p_.w.data()->data();
      T* s = p_.s.data()->data();
      T* f = p_.f.data()->data();
      T* tq = p_.torque.data()->data();
      const auto written_soon = [&](std::size_t k) { // the lines this pass writes
        detail::prefetchw_group(s, k);
        detail::prefetchw_group(v, k);
        if constexpr (Law::needs_spin)
          detail::prefetchw_group(w, k);
      };
      detail::sweep(i0, i1, exclusive, written_soon, [&](std::size_t i) GDEM_LAMBDA_INLINE {
        T vx = v[3 * i], vy = v[3 * i + 1], vz = v[3 * i + 2];
        if (moving) { // the thermostat-free scaling exp(-(L + ...) dt/2), upper triangular
          vx = s00 * vx + s01 * vy + s02 * vz;
          vy = s11 * vy + s12 * vz;
          vz = s22 * vz;
        }
        const T hm = h * p_.inv_mass[i];
        vx += hm * f[3 * i];
        vy += hm * f[3 * i + 1];
        vz += hm * f[3 * i + 2];
        f[3 * i] = f[3 * i + 1] = f[3 * i + 2] = T(0); // the force pass accumulates into zeros
        v[3 * i] = vx;
        v[3 * i + 1] = vy;
        v[3 * i + 2] = vz;
        T wx = w[3 * i], wy = w[3 * i + 1], wz = w[3 * i + 2];
        if constexpr (Law::needs_spin) {
          const T hi = h * p_.inv_inertia[i];
          wx += hi * tq[3 * i];
          wy += hi * tq[3 * i + 1];
          wz += hi * tq[3 * i + 2];
          tq[3 * i] = tq[3 * i + 1] = tq[3 * i + 2] = T(0);
          w[3 * i] = wx;
          w[3 * i + 1] = wy;
          w[3 * i + 2] = wz;
        }
        const T dsx = g00 * vx + g01 * vy + g02 * vz, dsy = g11 * vy + g12 * vz, dsz = g22 * vz;
        ds2max = std::max(ds2max, dsx * dsx + dsy * dsy + dsz * dsz);
        const vec3<T> sn = triclinic_cell<T>::wrap(
            vec3<T>(s[3 * i] + dsx, s[3 * i + 1] + dsy, s[3 * i + 2] + dsz));
        s[3 * i] = sn[0];
        s[3 * i + 1] = sn[1];
        s[3 * i + 2] = sn[2];
      });
      motion_[thread] = ds2max;
    });
    motion_noted_ = true;
    forces_zeroed_ = true;
    if constexpr (!Law::needs_spin)
      if (!torques_zero_) { // untouched by the pass above and by the force pass
        for (auto& x : p_.torque)
          x.setZero();
        torques_zero_ = true;
      }
    if (moving) {
      cell_.set_h(h_new);
      if (opt_.flips && cell_.needs_flip(opt_.flip_threshold))
        flip();
    }
    // The second half kick; for ensembles that read the stress it also sums the kinetic tensor
    // sum m v' (x) v' (six components per slot of for_particles or force chunk, reduced in slot
    // order). The force pass applies it to each particle as soon as its force is complete (one
    // thread: bitwise the same arithmetic and order as a separate pass, while the particle is
    // still in cache).
    const kick_coefficients kc{h, moving, s00, s01, s02, s11, s12, s22};
    if (!compute_forces(opt_.dt, &kc)) {
      kinetic_parts_.assign(6 * particle_slots(), T(0));
      for_particles([&](std::size_t i0, std::size_t i1, std::size_t thread) {
        end_kick(i0, i1, kc, &kinetic_parts_[6 * thread]);
      });
    }
    kinetic_fresh_ = ensemble_uses_stress();
    {
      const detail::scoped_timer t_ens(timer(&step_timings::ensemble));
      compute_stress();
      ens_.half_kick(context(h));
    }
    ++steps_;
    time_ += dt;
  }

  void run(std::uint64_t nsteps) {
    for (std::uint64_t k = 0; k < nsteps; ++k)
      step();
  }

  /// Lattice reduction now (THEORY.md section 3): positions do not move, lists are rebuilt.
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
    const std::size_t n = p_.size();
    detail::require(order.size() == n, "reorder.order", "must be a permutation of the slots");
    std::vector<std::uint32_t>& slot = sort_slot_; // scratch: a sort allocates nothing
    slot.assign(n, static_cast<std::uint32_t>(n));
    for (std::size_t k = 0; k < n; ++k) {
      detail::require(order[k] < n && slot[order[k]] == n, "reorder.order",
                      "must be a permutation of the slots");
      slot[order[k]] = static_cast<std::uint32_t>(k);
    }
    p_.permute(order, sort_seen_);
    for (auto& pr : pairs_)
      pr = {slot[pr.i], slot[pr.j]};
    list_in_strategy_order_ = false;
    force_rebuild_ = true;
  }

  /// The active contact histories (tangential springs) by particle id, canonical orientation
  /// (a < b), sorted by (a, b): with state(), cell() and an ensemble's cell momentum, the state a
  /// checkpoint keeps (io/checkpoint.hpp). Empty for a law without history.
  [[nodiscard]] std::vector<id_history<typename Law::history_type>> contact_histories() const {
    std::vector<id_history<typename Law::history_type>> out;
    history_.active(pairs_, p_.id, out);
    return out;
  }

  /// Give the pairs these histories (every other pair: none), as on a restart: the pair list is
  /// rebuilt (and the particles sorted, when spatial sorting is on, so that two restarts from
  /// the same state sort alike), the histories are matched by particle id, and the forces and
  /// stress are recomputed without advancing the springs (history_dt = 0, as LAMMPS's setup
  /// does on a restart). The springs afterwards are exactly the given ones, also where the
  /// Coulomb cap of that force pass would have rescaled them. The forces differ from the
  /// uninterrupted run's only in the damping terms, which see the stored velocities v(t) where
  /// the running integrator used the half-step ones: a restarted run agrees with it to
  /// O(gamma dt) in the first step's forces, not bitwise; two restarts from the same state
  /// agree bitwise. A contact whose pair is not in the rebuilt list (farther apart than the
  /// cutoff and skin, or of an id no particle has) is dropped. Returns the number of pairs
  /// holding an active history afterwards. Throws parameter_error("contact_histories") for
  /// ids a >= b, an id above the largest particle id, or a pair given twice; the simulation is
  /// then unchanged.
  std::size_t set_contact_histories(const std::vector<id_history<typename Law::history_type>>& h) {
    particle_id max_id = 0;
    for (const auto id : p_.id)
      max_id = std::max(max_id, id);
    history_.load(h, max_id);
    histories_given_ = Law::has_history;
    force_rebuild_ = true;
    forces_zeroed_ = false;
    kinetic_fresh_ = false; // summed again in the (possibly new) particle order
    motion_noted_ = false;
    if (opt_.sort_every > 0)
      builds_since_sort_ = opt_.sort_every - 1;
    compute_forces(T(0));
    histories_given_ = false;         // consumed (also by a strategy that did not rebuild)
    if constexpr (Law::has_history) { // the pass may have re-capped sliding springs: undo
      history_.load(h, max_id);
      history_.restore(pairs_, p_.id);
      touched_valid_ = false;
    }
    compute_stress();
    return history_.active_count();
  }

  /// One fused pass over the pair list: forces, torques, contact virial and contact counts.
  /// `history_dt` is the time over which tangential springs advance (the step; 0 freezes them,
  /// as the Boost.odeint adaptor needs).
  void compute_forces() { compute_forces(opt_.dt); }
  void compute_forces(T history_dt) { compute_forces(history_dt, nullptr); }

private:
  /// Coefficients of the end-of-step half kick v' <- S (v' + h f/m), w += h t/I (S upper
  /// triangular; identity unless the cell moves).
  struct kick_coefficients {
    T h;
    bool moving;
    T s00, s01, s02, s11, s12, s22;
  };
  /// The end-of-step half kick of particles [i0, i1); adds sum m v' (x) v' to k[0..5] (xx, xy,
  /// xz, yy, yz, zz) for the ensembles that read the stress (k is left unchanged otherwise).
  void end_kick(std::size_t i0, std::size_t i1, const kick_coefficients& c, T* k) {
    T* v = p_.v.data()->data();
    T* w = p_.w.data()->data();
    const T* f = p_.f.data()->data();
    const T* tq = p_.torque.data()->data();
    const T h = c.h;
    // One running sum per thread across calls (bitwise the sum of a single pass).
    T kxx = k[0], kxy = k[1], kxz = k[2], kyy = k[3], kyz = k[4], kzz = k[5];
    const bool exclusive = threads_share_lines();
    const auto written_soon = [&](std::size_t q) {
      detail::prefetchw_group(v, q);
      if constexpr (Law::needs_spin)
        detail::prefetchw_group(w, q);
    };
    detail::sweep(i0, i1, exclusive, written_soon, [&](std::size_t i) GDEM_LAMBDA_INLINE {
      const T hm = h * p_.inv_mass[i];
      T vx = v[3 * i] + hm * f[3 * i], vy = v[3 * i + 1] + hm * f[3 * i + 1],
        vz = v[3 * i + 2] + hm * f[3 * i + 2];
      if (c.moving) {
        vx = c.s00 * vx + c.s01 * vy + c.s02 * vz;
        vy = c.s11 * vy + c.s12 * vz;
        vz = c.s22 * vz;
      }
      v[3 * i] = vx;
      v[3 * i + 1] = vy;
      v[3 * i + 2] = vz;
      if constexpr (ensemble_uses_stress()) {
        const T m = p_.mass[i];
        kxx += m * vx * vx;
        kxy += m * vx * vy;
        kxz += m * vx * vz;
        kyy += m * vy * vy;
        kyz += m * vy * vz;
        kzz += m * vz * vz;
      }
      if constexpr (Law::needs_spin) {
        const T hi = h * p_.inv_inertia[i];
        w[3 * i] += hi * tq[3 * i];
        w[3 * i + 1] += hi * tq[3 * i + 1];
        w[3 * i + 2] += hi * tq[3 * i + 2];
      }
    });
    k[0] = kxx, k[1] = kxy, k[2] = kxz, k[3] = kyy, k[4] = kyz, k[5] = kzz;
  }

  /// The force pass; with `kick`, it also applies the end-of-step kick to each particle once its
  /// force is complete and returns true (threads: after their deferred forces; one thread: as
  /// the rows are done, which needs every list pair to have i < j, else it returns false).
  bool compute_forces(T history_dt, const kick_coefficients* kick) {
    {
      const detail::scoped_timer t_nb(timer(&step_timings::neighbour));
      update_pairs();
      // The first build sorts (builds_since_sort_ starts at sort_every - 1). Builds are counted
      // by the strategy's rebuild_count() (a nested list's refilterings do not count).
      const std::size_t builds = nb_.rebuild_count();
      const bool new_build = rebuilt_ && builds != builds_seen_;
      builds_seen_ = builds;
      if (opt_.sort_every > 0 && new_build && ++builds_since_sort_ >= opt_.sort_every) {
        // Spatial sorting keeps partners close in memory; the list is rebuilt for the new order.
        builds_since_sort_ = 0;
        spatial_sort();
        update_pairs();
      }
    }
    const detail::scoped_timer t_forces(timer(&step_timings::forces));
    const std::size_t n = p_.size();
    const bool zeroed = forces_zeroed_;
    forces_zeroed_ = false;
    const int nt = threads_for(pairs_.size());
    if (nt > 1 && chunk_.empty())
      plan_parts();
    sync_touched();
    if (kick)
      kinetic_parts_.assign(6 * (nt > 1 ? chunk_.size() - 1 : 1), T(0));
    auto serial = [&] {
      pair_totals tot;
      const bool fuse = kick != nullptr && rows_ordered_;
      T* k = kinetic_parts_.data();
      accumulate(0, n, p_.f.data(), p_.torque.data(), !zeroed, history_dt, tot, contact_buffer_, 0,
                 std::size_t(-1), nullptr, [&](std::size_t i0, std::size_t i1) {
                   if (fuse)
                     end_kick(i0, i1, *kick, k);
                 });
      virial_ = tot.virial;
      contacts_ = tot.touching;
      force_bearing_ = tot.bearing;
      return fuse;
    };
    if (nt <= 1)
      return serial();
    return parted_forces(nt, zeroed, history_dt, kick);
  }

public:
  /// One touching pair as seen by a sampling pass.
  struct contact_sample {
    std::uint32_t i, j;
    vec3<T> normal; ///< unit normal from j to i
    vec3<T> branch; ///< r_ij (minimum image)
    T normal_force; ///< F_n, damping included (> 0: force bearing)
  };

  /// A cheap pass over the pair list for sampling steps (fabric, coordination): every touching
  /// pair with its normal and normal force, evaluated at the current velocities on copies of the
  /// histories (nothing in the simulation changes).
  void sample_contacts(std::vector<contact_sample>& out) const {
    out.clear();
    const mat3<T> l = ens_.velocity_gradient();
    const auto& hist = history_.values();
    for (std::size_t k = 0; k < pairs_.size(); ++k) {
      const std::uint32_t i = pairs_[k].i, j = pairs_[k].j;
      const vec3<T> r = cell_.min_image(p_.s[i], p_.s[j]);
      const T rsum = p_.radius[i] + p_.radius[j];
      const T d2 = r.squaredNorm();
      if (d2 >= rsum * rsum)
        continue;
      const T dist = std::sqrt(d2);
      const contact_geometry<T> g = geometry(i, j, r, dist, l, true);
      auto h = hist[k];
      const contact_result<T> c = law_.evaluate(g, h, T(0));
      out.push_back({i, j, g.n, r, c.normal_force});
    }
  }

  // ---- observables ------------------------------------------------------------------------------
  /// Parts of the threaded force pass (0: one thread; see plan_parts): the result depends on
  /// this number, not on the thread count.
  [[nodiscard]] std::size_t force_parts() const noexcept {
    return chunk_.empty() ? 0 : chunk_.size() - 1;
  }
  /// The threads' current blocks of force parts: thread t starts with the parts
  /// [b[t], b[t + 1]) (empty before the first threaded pass). They follow the share of the
  /// parts each thread has been taking (detail::adapt_blocks): unequal blocks mean unequal
  /// cores. Diagnostics only; the result does not depend on them.
  [[nodiscard]] const std::vector<std::size_t>& force_blocks() const noexcept { return own_; }
  [[nodiscard]] const particles<T>& state() const noexcept { return p_; }
  /// Mutable access for set-up (velocities, ...). Call `refresh()` after changing positions.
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
    compute_forces();
    compute_stress();
  }
  [[nodiscard]] const triclinic_cell<T>& cell() const noexcept { return cell_; }
  /// Make the current cell the reference of the deformation gradient (F = I from now on).
  void reset_deformation_reference() { cell_.reset(cell_.h()); }
  [[nodiscard]] const Law& law() const noexcept { return law_; }
  [[nodiscard]] Ensemble& ensemble() noexcept { return ens_; }
  [[nodiscard]] const Ensemble& ensemble() const noexcept { return ens_; }
  [[nodiscard]] const Neighbour& neighbour() const noexcept { return nb_; }
  [[nodiscard]] const pair_vector& pairs() const noexcept { return pairs_; }
  [[nodiscard]] const contact_history<Law>& history() const noexcept { return history_; }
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
    T e = 0;
    const auto& hist = history_.values();
    for (std::size_t k = 0; k < pairs_.size(); ++k) {
      const std::uint32_t i = pairs_[k].i, j = pairs_[k].j;
      const vec3<T> r = cell_.min_image(p_.s[i], p_.s[j]);
      const T rsum = p_.radius[i] + p_.radius[j];
      const T dist = r.norm();
      if (dist >= rsum)
        continue;
      const contact_geometry<T> g = geometry(i, j, r, dist, mat3<T>::Zero(), false);
      if constexpr (Law::has_history)
        e += law_.energy(g, hist[k]);
      else
        e += law_.energy(g, contact_history<Law>::zero());
    }
    return e;
  }
  /// Total energy of the particles (kinetic + rotational + elastic).
  [[nodiscard]] T energy() const {
    return translational_energy() + rotational_energy() + potential_energy();
  }
  /// Extended energy: particle energy + the ensemble's cell terms (THEORY.md section 4).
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
  struct pair_totals {
    mat3<T> virial = mat3<T>::Zero();
    std::size_t touching = 0, bearing = 0;
  };
  /// Scratch of one kernel batch (see accumulate): structure of arrays, one lane per contact.
  static constexpr std::size_t batch_size = 64;
  /// Threads: particles per part of the force pass (at most max_parts parts; see plan_parts).
  static constexpr std::size_t particles_per_part = 625, max_parts = 32;
  static constexpr std::size_t prefetch_ahead = 16; ///< pairs ahead for the position prefetch
  /// Prefetch partners' records when the arrays the kernel gathers from exceed this size
  /// (measured: no gain at 2.7e4 particles; -25% time at 1.25e5; +4% cost at 1e3).
  static constexpr std::size_t prefetch_bytes = std::size_t(3) << 20;
  struct kernel_batch {
    static constexpr std::size_t B = batch_size;
    alignas(64) T rx[B], ry[B], rz[B], d2[B], ri[B], rj[B], mi[B], mj[B];
    alignas(64) T vx[B], vy[B], vz[B], wix[B], wiy[B], wiz[B], wjx[B], wjy[B], wjz[B];
    alignas(64) T ux[B], uy[B], uz[B];
    alignas(64) T fx[B], fy[B], fz[B], tix[B], tiy[B], tiz[B], tjx[B], tjy[B], tjz[B], fn[B];
    std::uint32_t k[B];
    typename Law::history_type h[B];
  };
  /// A force and torque on particle j from a pair of another force part (parted_forces).
  struct deferred_force {
    std::size_t j;
    T fx, fy, fz, tx, ty, tz;
  };
  struct force_buffer { ///< per thread: kernel scratch
    std::vector<kernel_batch> contacts;
  };

  /// First particle of thread t of nt in the force pass: the smallest i with
  /// rows_before(i) + i >= t (pairs + n) / nt, so that each thread gets about the same number of
  /// list pairs plus particles. (An even split by particle count gives the first thread the
  /// periodic-wrap pairs of a spatially sorted list: 11% more pairs at N = 10000.)
  [[nodiscard]] std::size_t work_split(std::size_t t, std::size_t nt) const noexcept {
    const std::size_t n = p_.size();
    if (t >= nt)
      return n;
    const std::size_t target = (row_[n] + n) * t / nt;
    std::size_t lo = 0, hi = n;
    while (lo < hi) {
      const std::size_t mid = lo + (hi - lo) / 2;
      if (row_[mid] + mid < target)
        lo = mid + 1;
      else
        hi = mid;
    }
    return lo;
  }

  /// Threads read other parts' positions and velocities in the force pass, so the lines the
  /// drift and the kick then write are often shared with another core: fetching them for
  /// writing ahead (PREFETCHW, detail::sweep) lets the stores proceed without waiting for each
  /// invalidation (two threads at N = 10000: median +2%, docs/performance.md item 16).
  [[nodiscard]] bool threads_share_lines() const noexcept {
    return chunk_.size() > 1 && detail::has_prefetchw();
  }

  /// Number of ranges for_particles runs over (and of the per-slot reductions).
  [[nodiscard]] std::size_t particle_slots() const noexcept {
    if (!chunk_.empty())
      return chunk_.size() - 1;
    return threads_for(4 * p_.size()) > 1 ? std::size_t(opt_.threads) : 1;
  }

  /// Threads: split the particles into P contiguous parts of about equal work (list rows plus
  /// particles, work_split), P = n / particles_per_part within [threads, max_parts], so that
  /// the threads can share the parts as they come free and a slower core takes fewer of them.
  /// P, and so the result, does not depend on the thread count while threads <= min(32, n / 625).
  void plan_parts() {
    const std::size_t n = p_.size();
    const std::size_t nt = static_cast<std::size_t>(threads_for(pairs_.size()));
    if (nt <= 1) {
      chunk_.clear();
      return;
    }
    const std::size_t parts = std::max(nt, std::min(max_parts, n / particles_per_part));
    chunk_.resize(parts + 1);
    for (std::size_t c = 0; c <= parts; ++c)
      chunk_[c] = work_split(c, parts);
    chunk_of_.resize(n);
    for (std::size_t c = 0; c < parts; ++c)
      for (std::size_t i = chunk_[c]; i < chunk_[c + 1]; ++i)
        chunk_of_[i] = static_cast<std::uint32_t>(c);
    defer_.resize(parts * parts);
    // Each bucket can take every listed pair from its source part to its destination (a bound on
    // the touching ones), so the force passes never grow them: a bucket grows here, with room to
    // spare, only when a new list has more such pairs than its capacity.
    // last_source_[c]: the lowest part with a listed pair into c (c itself if none).
    defer_bound_.assign(parts * parts, 0);
    last_source_.resize(parts);
    for (std::size_t c = 0; c < parts; ++c)
      last_source_[c] = static_cast<std::uint32_t>(c);
    for (const index_pair& pr : pairs_) {
      const std::uint32_t a = chunk_of_[pr.i], b = chunk_of_[pr.j];
      defer_bound_[a * parts + b] += a != b ? 1 : 0;
      last_source_[b] = std::min(last_source_[b], a); // (early kicks need ordered rows)
    }
    for (std::size_t q = 0; q < parts * parts; ++q)
      if (defer_[q].capacity() < defer_bound_[q])
        defer_[q].reserve(defer_bound_[q] + defer_bound_[q] / 4);
    // The parts whose last source is a: kick_parts_[kick_start_[a] .. kick_start_[a + 1]).
    kick_start_.assign(parts + 1, 0);
    for (std::size_t c = 0; c < parts; ++c)
      ++kick_start_[last_source_[c] + 1];
    for (std::size_t a = 0; a < parts; ++a)
      kick_start_[a + 1] += kick_start_[a];
    kick_parts_.resize(parts);
    fill_parts_.assign(kick_start_.begin(), kick_start_.end() - 1);
    for (std::size_t c = 0; c < parts; ++c)
      kick_parts_[fill_parts_[last_source_[c]]++] = static_cast<std::uint32_t>(c);
    kicked_.assign(parts, 0);
    claims_.resize(parts);
    // own_ is kept across re-plans: any contiguous blocks of the same part count are valid
    // (block_begin and adapt_blocks start from equal blocks when the count changes).
  }

  /// First part of thread t's block in a team of `team` (t = team: the part count).
  [[nodiscard]] std::size_t block_begin(std::size_t t, std::size_t team) const noexcept {
    const std::size_t parts = chunk_.size() - 1;
    if (own_.size() == team + 1 && own_.back() == parts)
      return own_[t];
    return parts * t / team;
  }

  /// Thread t of a team of `team` runs body(c, own) for parts c: first its own parts (own =
  /// true), the t-th of team contiguous blocks (block_begin), in ascending order, or descending
  /// with `own_descending` (the same particles each pass and step, so they stay in that core's
  /// cache); then, when done, the parts others have not yet claimed (own = false), from the far
  /// ends of their blocks (a slower core takes fewer). Every part runs once per `epoch`, which
  /// must be new for each call within a parallel region and the same for all threads. Returns the
  /// number of parts this thread ran. With `own_descending`, the parts an owner runs are always
  /// the top of its block and those taken from it the bottom, which parted_forces relies on: an
  /// owner claims downwards and others upwards, so a part taken above one the owner ran would
  /// have been tried by its taker after the owner's, and by the owner before it.
  template <class Body>
  std::size_t share_parts(std::size_t t, std::size_t team, std::uint64_t epoch, Body&& body,
                          bool own_descending = false) {
    const auto claim = [&](std::size_t c) {
      // Acquire: an owner that finds a part taken must see everything its taker did before
      // (the ordering of owner-run and taken parts below depends on it).
      std::uint64_t seen = claims_[c].load(std::memory_order_acquire);
      return seen != epoch &&
             claims_[c].compare_exchange_strong(seen, epoch, std::memory_order_acq_rel);
    };
    const auto run = [&](std::size_t c, bool own) {
      if constexpr (std::is_invocable_v<Body&, std::size_t, bool>)
        body(c, own);
      else
        body(c);
    };
    std::size_t ran = 0;
    const std::size_t b0 = block_begin(t, team), b1 = block_begin(t + 1, team);
    for (std::size_t q = 0; q < b1 - b0; ++q) {
      const std::size_t c = own_descending ? b1 - 1 - q : b0 + q;
      if (claim(c)) {
        run(c, true);
        ++ran;
      }
    }
    for (std::size_t o = 1; o < team; ++o) {
      const std::size_t u = (t + o) % team, first = block_begin(u, team),
                        end = block_begin(u + 1, team);
      for (std::size_t q = 0; q < end - first; ++q) {
        const std::size_t c = own_descending ? first + q : end - 1 - q;
        if (claim(c)) {
          run(c, false);
          ++ran;
        }
      }
    }
    return ran;
  }

  /// The threaded force pass (deterministic: the result depends on the parts of plan_parts
  /// only, not on which thread takes which part, nor on the thread count once P is fixed).
  /// With every list pair stored as i < j (rows_ordered_), the forces on part c come from its
  /// own rows and from lower parts (its sources), and each force is summed in one canonical
  /// order: c's own rows in row order, then the sources in descending part order. An owner runs
  /// its block downwards (share_parts), so a part it runs writes directly into the parts above it
  /// in the block (already done, in that order); the pairs into other blocks, and all of a part
  /// taken from another thread's block (those are below every part its owner runs), go to
  /// defer_[a * P + b]. After a barrier, each part b adds its deferred forces in descending order
  /// of their source parts a, all below its direct sources, and gets the end-of-step kick. A part
  /// whose lowest source (last_source_) its owner has just run is complete then and is kicked at
  /// once, while in cache. Without ordered rows every pair outside its own part is deferred.
  /// Pair sums are added in part order.
  bool parted_forces(int nt, bool zeroed, T history_dt, const kick_coefficients* kick) {
    const std::size_t parts = chunk_.size() - 1;
    const std::uint64_t e0 = (claim_epoch_ += 2) - 1;
    chunk_tot_.assign(parts, pair_totals{});
    buffers_.resize(static_cast<std::size_t>(nt));
    busy_.assign(static_cast<std::size_t>(nt), -1.0); // -1: not in the team
    ran_.assign(static_cast<std::size_t>(nt), 0);
    std::size_t team_size = 1;
    vec3<T>* f = p_.f.data();
    vec3<T>* tq = p_.torque.data();
    const bool ordered = rows_ordered_;
#if defined(_OPENMP)
#pragma omp parallel num_threads(nt)
#endif
    {
#if defined(_OPENMP)
      const auto t = static_cast<std::size_t>(omp_get_thread_num());
#else
      const std::size_t t = 0;
#endif
#if defined(_OPENMP)
      const auto team = static_cast<std::size_t>(omp_get_num_threads());
#else
      const std::size_t team = 1;
#endif
      if (t == 0)
        team_size = team;
      auto& scratch = buffers_[t].contacts;
      double busy = 0;
      // Parts above the block's first owner-run part are finished when a lower one writes into
      // them; with unordered rows a part writes directly into itself only.
      const std::size_t block_end = block_begin(t + 1, team);
      ran_[t] = share_parts(
          t, team, e0,
          [&](std::size_t a, bool own) {
            const auto t_start = timing_ ? std::chrono::steady_clock::now()
                                         : std::chrono::steady_clock::time_point{};
            const std::size_t i0 = chunk_[a], i1 = chunk_[a + 1];
            if (!zeroed)
              for (std::size_t i = i0; i < i1; ++i) {
                f[i].setZero();
                tq[i].setZero();
              }
            for (std::size_t b = 0; b < parts; ++b)
              defer_[a * parts + b].clear();
            const std::size_t top = own && ordered ? block_end : a + 1;
            accumulate(i0, i1, f, tq, false, history_dt, chunk_tot_[a], scratch, i0, chunk_[top],
                       &defer_[a * parts]);
            if (kick && ordered) // the parts whose last source was a, in [a, top): complete
              for (std::size_t q = kick_start_[a]; q < kick_start_[a + 1]; ++q) {
                const std::size_t c = kick_parts_[q];
                if (c < top) {
                  end_kick(chunk_[c], chunk_[c + 1], *kick, &kinetic_parts_[6 * c]);
                  kicked_[c] = e0;
                }
              }
            if (timing_)
              busy +=
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
          },
          true);
      busy_[t] = busy;
#if defined(_OPENMP)
#pragma omp barrier
#endif
      share_parts(t, team, e0 + 1, [&](std::size_t b) {
        if (kicked_[b] == e0) // complete in the first phase: nothing was deferred to it
          return;
        for (std::size_t a = parts; a-- > 0;)
          for (const deferred_force& d : defer_[a * parts + b]) {
            f[d.j] += vec3<T>(d.fx, d.fy, d.fz);
            tq[d.j] += vec3<T>(d.tx, d.ty, d.tz);
          }
        if (kick)
          end_kick(chunk_[b], chunk_[b + 1], *kick, &kinetic_parts_[6 * b]);
      });
    }
    if (team_size > 1 && parts >= team_size) {
      ran_.resize(team_size);
      detail::adapt_blocks(own_, share_, ran_, parts);
    }
    virial_.setZero();
    contacts_ = force_bearing_ = 0;
    for (const auto& x : chunk_tot_) {
      virial_ += x.virial;
      contacts_ += x.touching;
      force_bearing_ += x.bearing;
    }
    if (timing_) {
      const double slowest = *std::max_element(busy_.begin(), busy_.end());
      for (const double x : busy_)
        if (x >= 0)
          timings_.force_wait += slowest - x;
      timings_.parted_contacts += contacts_;
      for (const auto& d : defer_)
        timings_.deferred_contacts += d.size();
    }
    return kick != nullptr;
  }

  int threads_for(std::size_t pairs) const noexcept {
#if defined(_OPENMP)
    if (opt_.threads > 1 && pairs >= 4096)
      return static_cast<int>(opt_.threads);
#endif
    (void)pairs;
    return 1;
  }

  /// Pair geometry and kinematics for the contact law (THEORY.md section 2): r = r_ij (minimum
  /// image), dist = |r|; v_ij includes the affine term L r_ij when `affine`.
  GDEM_ALWAYS_INLINE contact_geometry<T> geometry(std::uint32_t i, std::uint32_t j,
                                                  const vec3<T>& r, T dist, const mat3<T>& l,
                                                  bool affine) const {
    contact_geometry<T> g;
    g.n = r * (T(1) / dist);
    g.dist = dist;
    g.ri = p_.radius[i];
    g.rj = p_.radius[j];
    g.delta = g.ri + g.rj - dist;
    g.inv_rsum = T(1) / (g.ri + g.rj);
    g.meff = p_.mass[i] * p_.mass[j] / (p_.mass[i] + p_.mass[j]);
    g.vij = p_.v[i] - p_.v[j];
    if (affine)
      g.vij.noalias() += l * r;
    if constexpr (Law::needs_spin) {
      g.wi = p_.w[i];
      g.wj = p_.w[j];
    } else {
      g.wi.setZero();
      g.wj.setZero();
    }
    return g;
  }

  /// Run f(i0, i1) over the particles in `particle_slots()` ranges: the force chunks, taken
  /// by the threads as they come free (plan_parts); else one contiguous range per thread
  /// (static partition); one range when single-threaded. f may also take the slot index as a
  /// third argument: a slot is a fixed particle range, whichever thread runs it.
  template <class F>
  void for_particles(F&& f) {
    const std::size_t n = p_.size();
    const int nt = threads_for(4 * n);
    auto call = [&](std::size_t i0, std::size_t i1, std::size_t t) {
      if constexpr (std::is_invocable_v<F&, std::size_t, std::size_t, std::size_t>)
        f(i0, i1, t);
      else
        f(i0, i1);
    };
    if (nt <= 1) {
      call(std::size_t{0}, n, std::size_t{0});
      return;
    }
#if defined(_OPENMP)
    if (!chunk_.empty()) {
      const std::uint64_t e = ++claim_epoch_;
#pragma omp parallel num_threads(nt)
      share_parts(static_cast<std::size_t>(omp_get_thread_num()),
                  static_cast<std::size_t>(omp_get_num_threads()), e,
                  [&](std::size_t c) { call(chunk_[c], chunk_[c + 1], c); });
      return;
    }
#pragma omp parallel num_threads(nt)
    {
      const auto t = static_cast<std::size_t>(omp_get_thread_num());
      const auto m = static_cast<std::size_t>(omp_get_num_threads()); // <= nt
      call(n * t / m, n * (t + 1) / m, t);
    }
#endif
  }

  /// Ask the neighbour strategy for the list; remap histories by id after a rebuild.
  void update_pairs() {
    if constexpr (requires(Neighbour & nb, T ds) { nb.note_motion(ds); }) {
      if (motion_noted_) {
        T m = 0;
        for (const T x : motion_)
          m = std::max(m, x);
        nb_.note_motion(std::sqrt(m));
      }
    }
    motion_noted_ = false;
    {
      const detail::scoped_timer t_lists(timer(&step_timings::neighbour_lists));
      rebuilt_ = nb_.update(p_, cell_, cutoff_, force_rebuild_, scratch_pairs_);
    }
    if (rebuilt_) {
      // A strategy that knows where its new pairs were in its previous list (a nested list's
      // refiltering) lets the histories move by slot; otherwise they are matched by particle id.
      // Slots apply only while neither list was regrouped here (both in the strategy's order).
      const std::vector<std::uint32_t>* from = nullptr;
      if constexpr (requires(const Neighbour& nb) {
                      { nb.previous_slots() } -> std::same_as<const std::vector<std::uint32_t>*>;
                    })
        from = list_in_strategy_order_ && !histories_given_ ? nb_.previous_slots() : nullptr;
      const bool by_slot = from != nullptr && from->size() == scratch_pairs_.size() &&
                           detail::grouped_by_first(scratch_pairs_);
      if (!by_slot && !histories_given_) // given histories (a restart) replace the current ones
        history_.save(pairs_, p_.id);
      histories_given_ = false;
      pairs_.swap(scratch_pairs_);
      list_in_strategy_order_ = group_pairs();
      if (by_slot) {
        history_.remap(*from);
        remap_touched(*from); // the flags move with the springs
      } else {
        history_.restore(pairs_, p_.id);
        touched_valid_ = false; // rebuilt by compute_forces before the kernel reads them
      }
      plan_parts();
    }
    force_rebuild_ = false;
  }

  /// Order particles by linked-cell bin (z, then y, then x) with a stable counting sort.
  void spatial_sort() {
    const std::size_t n = p_.size();
    const T rc = cutoff_ + nb_.skin();
    int nb[3];
    for (int k = 0; k < 3; ++k)
      nb[k] = std::max(1, static_cast<int>(std::floor(cell_.width(k) / rc)));
    const std::size_t nbins = static_cast<std::size_t>(nb[0]) * nb[1] * nb[2];
    if (nbins > 4 * n + 64)
      return;                                    // too dilute to matter
    std::vector<std::uint32_t>& key = sort_key_; // scratch kept across sorts
    std::vector<std::uint32_t>& start = sort_start_;
    key.resize(n);
    detail::assign_grow(start, nbins + 1, 0u);
    for (std::size_t i = 0; i < n; ++i) {
      int b[3];
      for (int k = 0; k < 3; ++k)
        b[k] = std::clamp(static_cast<int>(p_.s[i][k] * T(nb[k])), 0, nb[k] - 1);
      key[i] = static_cast<std::uint32_t>(b[0] + nb[0] * (b[1] + nb[1] * b[2]));
      ++start[key[i] + 1];
    }
    for (std::size_t b = 0; b < nbins; ++b)
      start[b + 1] += start[b];
    std::vector<std::size_t>& order = sort_order_;
    order.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      order[start[key[i]]++] = i;
    reorder(order);
  }

  /// touched_ from the histories (a nonzero history: touched), after the list or the histories
  /// changed other than by the force kernel.
  void sync_touched() {
    if constexpr (std::same_as<typename Law::history_type, vec3<T>>) {
      const auto& h = history_.values();
      if (touched_valid_ && touched_.size() == h.size())
        return;
      touched_.resize(h.size());
      for (std::size_t k = 0; k < h.size(); ++k)
        touched_[k] = static_cast<std::uint8_t>(int{h[k][0] != T(0)} | int{h[k][1] != T(0)} |
                                                int{h[k][2] != T(0)});
      touched_valid_ = true;
    }
  }

  /// touched_ for a new list whose pair k was pair from[k] of the previous one (new: from[k] past
  /// its end), as contact_history::remap moves the springs; invalid flags stay invalid.
  void remap_touched(const std::vector<std::uint32_t>& from) {
    if (!touched_valid_)
      return;
    const std::size_t old = touched_.size();
    touched_scratch_.resize(from.size());
    for (std::size_t k = 0; k < from.size(); ++k)
      touched_scratch_[k] = from[k] < old ? touched_[from[k]] : std::uint8_t(0);
    touched_.swap(touched_scratch_);
  }

  /// Default of accumulate's `finish`: nothing to do when particles' forces are complete.
  struct no_finish {
    void operator()(std::size_t, std::size_t) const noexcept {}
  };

  /// The force kernel over the rows [r0, r1) of the pair list (grouped by first index, `row_`):
  /// forces and torques into f/tq (zeroed first when `zero`), contact virial and counts into tot.
  /// Forces on particles j outside [own0, own1) go to deferred[part of j] (see parted_forces).
  /// The list is consumed in batches of up to `batch_size` touching pairs, each in four passes:
  ///   1. distances of the next pairs (positions, radii) until the batch is full: a touching
  ///      pair is appended (written unconditionally, kept by advancing the count) with its
  ///      branch vector — no data-dependent branch; a vector history is zeroed when its pair
  ///      was touching at its last evaluation and is apart now (touched_: a rare, predictable
  ///      branch), a non-vector one is copied to the batch and reset;
  ///   2. gather the particles' radii, masses, velocities and spins into the batch (SoA);
  ///   3. geometry and contact law lane by lane: for a lane_contact_law a branch-free loop the
  ///      compiler vectorises across contacts (with -fno-math-errno, which gdem::gdem sets, for
  ///      its square roots); otherwise law.evaluate() per contact;
  ///   4. scatter forces and torques, write histories back, sum the virial.
  /// Reduced coordinates are wrapped into [0,1), so a reduced difference lies in (-1, 1) and its
  /// minimum image is d - round_small(d).
  template <class Finish = no_finish>
  void accumulate(std::size_t r0, std::size_t r1, vec3<T>* f, vec3<T>* tq, bool zero, T history_dt,
                  pair_totals& tot, std::vector<kernel_batch>& scratch, std::size_t own0 = 0,
                  std::size_t own1 = std::size_t(-1),
                  std::vector<deferred_force>* deferred = nullptr, Finish finish = {}) {
    const std::size_t n = p_.size();
    if (zero)
      for (std::size_t i = 0; i < n; ++i) {
        f[i].setZero();
        tq[i].setZero();
      }
    const mat3<T>& hm = cell_.h();
    const T h00 = hm(0, 0), h01 = hm(0, 1), h02 = hm(0, 2), h11 = hm(1, 1), h12 = hm(1, 2),
            h22 = hm(2, 2);
    auto* hist = history_.values().data();
    std::uint8_t* was = touched_.data();
    const vec3<T>* ps = p_.s.data();
    const T* prad = p_.radius.data();
    const vec3<T>* pv = p_.v.data();
    const vec3<T>* pw = p_.w.data();
    const T* pm = p_.mass.data();
    const index_pair* pr = pairs_.data();
    const mat3<T> l = ens_.velocity_gradient();
    const T l00 = l(0, 0), l01 = l(0, 1), l02 = l(0, 2), l10 = l(1, 0), l11 = l(1, 1),
            l12 = l(1, 2), l20 = l(2, 0), l21 = l(2, 1), l22 = l(2, 2);
    T w00 = 0, w01 = 0, w02 = 0, w10 = 0, w11 = 0, w12 = 0, w20 = 0, w21 = 0, w22 = 0;
    std::size_t bearing = 0, touching = 0;
    if (scratch.empty())
      scratch.resize(1);
    kernel_batch& s = scratch[0];
    constexpr bool lanes = lane_contact_law<Law>;
    constexpr bool vec_history = std::same_as<typename Law::history_type, vec3<T>>;
    std::size_t k = row_[r0];
    const std::size_t k_end = row_[r1];
    std::size_t done = r0;                                     // particles [r0, done) are finished
    const bool prefetch = n * 17 * sizeof(T) > prefetch_bytes; // s, R, v', w, m, f, torque
    while (k < k_end) {
      // 1. Distances; touching pairs to the batch.
      std::size_t m = 0;
      for (; k < k_end && m < batch_size; ++k) {
        // The partners are scattered over a window of the particle arrays that outgrows the
        // caches for large systems: fetch the pair's records for the gather and scatter below
        // while the distances are computed, and the positions of a pair further down the list.
        // (Small systems stay in cache, where the hints only cost instructions.)
        if (prefetch) {
          const std::size_t kn = std::min(k + prefetch_ahead, k_end - 1);
          const std::uint32_t jn = pr[kn].j;
          GDEM_PREFETCH(&ps[jn], 0);
          GDEM_PREFETCH(&prad[jn], 0);
          if constexpr (vec_history) // read by the gather and written by the scatter
            GDEM_PREFETCH(&hist[kn], 1);
          const std::uint32_t j = pr[k].j;
          GDEM_PREFETCH(&pv[j], 0);
          GDEM_PREFETCH(&pm[j], 0);
          if constexpr (Law::needs_spin)
            GDEM_PREFETCH(&pw[j], 0);
          if (j >= own0 && j < own1) { // another thread's particle is deferred, not written
            GDEM_PREFETCH(&f[j], 1);
            if constexpr (Law::needs_spin)
              GDEM_PREFETCH(&tq[j], 1);
          }
        }
        const std::uint32_t pi = pr[k].i, pj = pr[k].j;
        const T* a = ps[pi].data();
        const T* b = ps[pj].data();
        T dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
        dx -= detail::round_small(dx);
        dy -= detail::round_small(dy);
        dz -= detail::round_small(dz);
        const T rz = h22 * dz, ry = h11 * dy + h12 * dz, rx = h00 * dx + h01 * dy + h02 * dz;
        const T d2 = rx * rx + ry * ry + rz * rz;
        s.rx[m] = rx;
        s.ry[m] = ry;
        s.rz[m] = rz;
        s.d2[m] = d2;
        s.k[m] = static_cast<std::uint32_t>(k);
        const T rsum = prad[pi] + prad[pj];
        std::uint32_t touch = d2 < rsum * rsum ? 1u : 0u;
        detail::opaque(touch); // a register value: no branch on the comparison
        if constexpr (Law::has_history) {
          if constexpr (vec_history) {
            // The spring resets when the contact opens (THEORY.md section 2). Only a pair that
            // touched at its last evaluation can have one (touched_), so the springs of pairs
            // apart are neither read nor rewritten here; a pair changes state rarely, so this
            // branch is predictable (one on `touch` itself is not).
            if (was[k] != touch) [[unlikely]] {
              was[k] = static_cast<std::uint8_t>(touch);
              if (touch == 0)
                hist[k].setZero();
            }
          } else {
            s.h[m] = hist[k];
            hist[k] = contact_history<Law>::zero();
          }
        }
        m += touch;
      }
      touching += m;
      // 2. Gather.
      for (std::size_t q = 0; q < m; ++q) {
        const index_pair p = pr[s.k[q]];
        const T* vi = pv[p.i].data();
        const T* vj = pv[p.j].data();
        s.ri[q] = prad[p.i];
        s.rj[q] = prad[p.j];
        s.mi[q] = pm[p.i];
        s.mj[q] = pm[p.j];
        s.vx[q] = vi[0] - vj[0];
        s.vy[q] = vi[1] - vj[1];
        s.vz[q] = vi[2] - vj[2];
        if constexpr (Law::needs_spin) {
          const T* wi = pw[p.i].data();
          const T* wj = pw[p.j].data();
          s.wix[q] = wi[0];
          s.wiy[q] = wi[1];
          s.wiz[q] = wi[2];
          s.wjx[q] = wj[0];
          s.wjy[q] = wj[1];
          s.wjz[q] = wj[2];
        }
        if constexpr (vec_history) {
          const vec3<T>& u = hist[s.k[q]];
          if constexpr (lanes) {
            s.ux[q] = u[0];
            s.uy[q] = u[1];
            s.uz[q] = u[2];
          } else
            s.h[q] = u;
        }
      }
      // 3. Geometry and law (THEORY.md section 2); one division gives 1/|r|, 1/(R_i + R_j) and
      // 1/(m_i + m_j); v_ij gets the affine term L r_ij (zero for a fixed cell).
      for (std::size_t q = 0; q < m; ++q) {
        contact_lane<T> c{};
        const T rx = s.rx[q], ry = s.ry[q], rz = s.rz[q];
        const T dist = std::sqrt(s.d2[q]);
        const T rsum = s.ri[q] + s.rj[q], msum = s.mi[q] + s.mj[q];
        const T qd = T(1) / (dist * rsum * msum);
        const T inv = rsum * msum * qd;
        c.nx = rx * inv;
        c.ny = ry * inv;
        c.nz = rz * inv;
        c.dist = dist;
        c.delta = rsum - dist;
        c.ri = s.ri[q];
        c.rj = s.rj[q];
        c.inv_rsum = dist * msum * qd;
        c.meff = s.mi[q] * s.mj[q] * (dist * rsum * qd);
        c.vx = s.vx[q] + (l00 * rx + l01 * ry + l02 * rz);
        c.vy = s.vy[q] + (l10 * rx + l11 * ry + l12 * rz);
        c.vz = s.vz[q] + (l20 * rx + l21 * ry + l22 * rz);
        if constexpr (Law::needs_spin) {
          c.wix = s.wix[q];
          c.wiy = s.wiy[q];
          c.wiz = s.wiz[q];
          c.wjx = s.wjx[q];
          c.wjy = s.wjy[q];
          c.wjz = s.wjz[q];
        }
        if constexpr (lanes) {
          if constexpr (vec_history) {
            c.ux = s.ux[q];
            c.uy = s.uy[q];
            c.uz = s.uz[q];
          }
          law_.evaluate_lane(c, history_dt);
          if constexpr (vec_history) {
            s.ux[q] = c.ux;
            s.uy[q] = c.uy;
            s.uz[q] = c.uz;
          }
        } else {
          detail::set_result(c, law_.evaluate(detail::geometry_of(c), s.h[q], history_dt));
        }
        s.fx[q] = c.fx;
        s.fy[q] = c.fy;
        s.fz[q] = c.fz;
        s.tix[q] = c.tix;
        s.tiy[q] = c.tiy;
        s.tiz[q] = c.tiz;
        s.tjx[q] = c.tjx;
        s.tjy[q] = c.tjy;
        s.tjz[q] = c.tjz;
        s.fn[q] = c.fn;
      }
      // 4. Scatter.
      for (std::size_t q = 0; q < m; ++q) {
        const std::uint32_t kk = s.k[q];
        const std::uint32_t i = pr[kk].i, j = pr[kk].j;
        const T fx = s.fx[q], fy = s.fy[q], fz = s.fz[q];
        T* fi = f[i].data();
        fi[0] += fx;
        fi[1] += fy;
        fi[2] += fz;
        if constexpr (Law::needs_spin) {
          T* ti = tq[i].data();
          ti[0] += s.tix[q];
          ti[1] += s.tiy[q];
          ti[2] += s.tiz[q];
        }
        if (j >= own0 && j < own1) [[likely]] {
          T* fj = f[j].data();
          // (fj -= fx here and fj += (-fx) from a bucket are bitwise the same, so the direct and
          // the deferred route give one result; this needs no FMA contraction of the scatter.)
          fj[0] -= fx;
          fj[1] -= fy;
          fj[2] -= fz;
          if constexpr (Law::needs_spin) {
            T* tj = tq[j].data();
            tj[0] += s.tjx[q];
            tj[1] += s.tjy[q];
            tj[2] += s.tjz[q];
          }
        } else if constexpr (Law::needs_spin) { // to the bucket of j's part
          deferred[chunk_of_[j]].push_back({j, -fx, -fy, -fz, s.tjx[q], s.tjy[q], s.tjz[q]});
        } else {
          deferred[chunk_of_[j]].push_back({j, -fx, -fy, -fz, T(0), T(0), T(0)});
        }
        if constexpr (Law::has_history) {
          if constexpr (lanes && vec_history)
            hist[kk] = vec3<T>(s.ux[q], s.uy[q], s.uz[q]);
          else
            hist[kk] = s.h[q];
        }
        const T rx = s.rx[q], ry = s.ry[q], rz = s.rz[q];
        w00 += rx * fx;
        w01 += rx * fy;
        w02 += rx * fz;
        w10 += ry * fx;
        w11 += ry * fy;
        w12 += ry * fz;
        w20 += rz * fx;
        w21 += rz * fy;
        w22 += rz * fz;
        bearing += s.fn[q] > T(0) ? 1 : 0;
      }
      // With every pair stored as i < j in row i, the rows below the next pair's are complete,
      // and so are the forces on the particles below it.
      const std::size_t upto = k < k_end ? std::size_t(pr[k].i) : r1;
      if (upto > done) {
        finish(done, upto);
        done = upto;
      }
    }
    if (r1 > done)
      finish(done, r1);
    mat3<T> virial;
    virial << w00, w01, w02, w10, w11, w12, w20, w21, w22;
    const std::size_t m = touching;
    tot.virial = virial;
    tot.touching = m;
    tot.bearing = bearing;
  }

  /// Group the pair list by its first index (stable counting sort) and fill row_; returns true
  /// if the list was grouped already (left as it is).
  bool group_pairs() {
    const bool grouped = detail::group_by_first(pairs_, p_.size(), scratch_pairs_, row_, fill_);
    rows_ordered_ = detail::rows_ordered(pairs_);
    return grouped;
  }

  void validate() {
    const std::size_t n = p_.size();
    detail::require(n >= 1, "system.particles", "need at least one particle");
    detail::require(opt_.dt > T(0), "run.dt", "time step must be > 0");
    detail::require(opt_.flip_threshold >= T(0.5) && opt_.flip_threshold < T(1),
                    "run.flip_threshold", "must be in [0.5, 1)");
    for (std::size_t i = 0; i < n; ++i)
      detail::require(p_.mass[i] > T(0), "particle.mass", "must be > 0");
    cutoff_ = T(2) * p_.max_radius();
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

  /// Ensembles that read the internal stress at half kicks (the barostats) declare
  /// `static constexpr bool uses_stress = true`; for the others it is computed on demand.
  static constexpr bool ensemble_uses_stress() {
    if constexpr (requires { Ensemble::uses_stress; })
      return Ensemble::uses_stress;
    else
      return true;
  }

  /// The barostat's inputs; 2 KE comes from the end-of-step kick's kinetic tensor while the
  /// velocities are unchanged since (mutable state() access or a new kick clears kinetic_fresh_).
  ensemble_context<T> context(T h) {
    if constexpr (ensemble_uses_stress())
      kinetic2_ = kinetic_fresh_ ? kinetic_.trace() : T(2) * translational_energy();
    return {cell_, sigma_, kinetic2_, p_.size(), h};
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
  pair_vector pairs_, scratch_pairs_;
  contact_history<Law> history_;
  bool force_rebuild_ = true;
  bool histories_given_ = false; ///< set_contact_histories loaded the table restore() reads
  bool rebuilt_ = false;
  std::size_t builds_since_sort_ = 0;
  std::size_t builds_seen_ = std::size_t(-1); ///< nb_.rebuild_count() at the last update
  std::vector<force_buffer> buffers_;
  std::vector<double> busy_; ///< per thread: time in the last force loop (timings only)
  std::vector<kernel_batch> contact_buffer_;
  std::vector<std::size_t> row_, fill_;
  // Scratch of spatial_sort and reorder (kept so that a sort allocates nothing once grown).
  std::vector<std::uint32_t> sort_key_, sort_start_, sort_slot_;
  std::vector<std::size_t> sort_order_;
  std::vector<std::uint8_t> sort_seen_;
  /// Per pair of pairs_: 1 if it touched at its last evaluation. 0 implies a zero history (the
  /// force kernel keeps this; sync_touched() rebuilds it from the histories after they change).
  std::vector<std::uint8_t> touched_, touched_scratch_;
  bool touched_valid_ = false;
  bool list_in_strategy_order_ = false; ///< pairs_ is the strategy's list, not regrouped here
  bool forces_zeroed_ = false;          ///< f and torque were zeroed by step()'s drift pass
  bool rows_ordered_ = false;           ///< every list pair has i < j (a particle's rows come last)
  bool torques_zero_ = false; ///< all torques are zero (laws without spin; cleared by state())
  std::vector<T> motion_;     ///< per slot: the largest |ds|^2 of the last drift pass
  // Threads (plan_parts): part c is the particle range [chunk_[c], chunk_[c + 1]) (empty: one
  // thread); chunk_of_[i] is particle i's part; defer_[a * P + b] holds the forces of part a's
  // pairs on particles of part b; chunk_tot_ the pair sums of each part.
  std::vector<std::size_t> chunk_;
  std::vector<std::uint32_t> chunk_of_;
  std::vector<std::vector<deferred_force>> defer_;
  std::vector<std::size_t> defer_bound_;   ///< per bucket: listed pairs between its two parts
  std::vector<std::uint32_t> last_source_; ///< per part: the lowest part with a pair into it
  std::vector<std::size_t> kick_start_;    ///< per part a: kick_parts_ range of last source a
  std::vector<std::uint32_t> kick_parts_;
  std::vector<std::size_t> fill_parts_;
  std::vector<std::uint64_t> kicked_; ///< per part: the epoch it was kicked in the first phase
  std::vector<pair_totals> chunk_tot_;
  /// Per part: the epoch it was last claimed in (share_parts). A copy starts unclaimed.
  class part_claims {
  public:
    part_claims() = default;
    part_claims(const part_claims& o) { reset(o.n_); }
    part_claims& operator=(const part_claims& o) {
      if (this != &o)
        reset(o.n_); // the epochs of the copied simulation's counter must all be new here
      return *this;
    }
    part_claims(part_claims&& o) noexcept : a_(std::move(o.a_)), n_(std::exchange(o.n_, 0)) {}
    part_claims& operator=(part_claims&& o) noexcept {
      a_ = std::move(o.a_);
      n_ = std::exchange(o.n_, 0);
      return *this;
    }
    ~part_claims() = default;
    /// n parts; keeps the claims when the count is unchanged (within one simulation).
    void resize(std::size_t n) {
      if (n != n_ || !a_)
        reset(n);
    }
    /// n parts, all unclaimed.
    void reset(std::size_t n) {
      a_ = n ? std::make_unique<slot[]>(n) : nullptr;
      for (std::size_t c = 0; c < n; ++c)
        a_[c].epoch.store(0, std::memory_order_relaxed);
      n_ = n;
    }
    std::atomic<std::uint64_t>& operator[](std::size_t c) noexcept { return a_[c].epoch; }

  private:
    struct alignas(64) slot { // one cache line each: claims of different parts do not collide
      std::atomic<std::uint64_t> epoch;
    };
    std::unique_ptr<slot[]> a_;
    std::size_t n_ = 0;
  };
  part_claims claims_;
  std::uint64_t claim_epoch_ = 0;
  // The threads' blocks of parts (share_parts): thread t owns [own_[t], own_[t + 1]) (empty:
  // equal blocks); share_ the smoothed number of parts each took, ran_ those of the last pass.
  std::vector<std::size_t> own_;
  std::vector<double> share_;
  std::vector<std::size_t> ran_;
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
