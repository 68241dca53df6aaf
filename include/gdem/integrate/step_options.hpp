// gdem/integrate/step_options.hpp — the integrator's settings and the time-step check.
#pragma once

#include "gdem/contact/concepts.hpp"
#include "gdem/core/particles.hpp"

#include <cstddef>
#include <sstream>

namespace gdem {

/// Integrator settings.
template <scalar T>
struct step_options {
  T dt = T(0);               ///< time step [sqrt(m/kn)]
  T flip_threshold = T(0.6); ///< flip when |tilt| exceeds this fraction of its length
  bool flips = true;         ///< lattice reduction on (keep the cell reduced in unbounded shear)
  T max_dt_omega = T(0.5);   ///< reject dt * omega_max above this (Verlet is unstable at 2)
  /// OpenMP threads; results depend on force_parts(), not on this count while
  /// threads <= min(32, n / 625).
  unsigned threads = 1;
  /// Spatially sort particles every this many neighbour-list builds (0: never; builds as the
  /// strategy's rebuild_count() counts them). Sorting changes particle slots (ids stay;
  /// histories follow ids): off by default so slots are stable.
  std::size_t sort_every = 0;
};

/// Throws parameter_error("run.dt") unless dt * omega_max <= max_dt_omega, with omega_max the
/// fastest contact mode of the lightest possible pair (docs/theory.md §1).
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

} // namespace gdem
