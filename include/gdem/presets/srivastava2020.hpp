// gdem/presets/srivastava2020.hpp — the paper's instantiation in one place: Srivastava, Silbert,
// Grest & Lechman, J. Fluid Mech. 907 A18 (2020).
//
//   law        hooke<T>: linear spring-dashpot with Cundall–Strack friction, calibrated by
//              calibrate_hooke (kn = kt = 1, gamma_n tc = 0.5, gamma_t = gamma_n/2,
//              dt = 0.02 tc; docs/theory.md §1, §2)
//   ensemble   constant_stress<T>: p_ext and tau_ext applied to a Parrinello–Rahman cell of
//              mass W_g = N kn a^2 / w_g^2 (docs/theory.md §4)
//   neighbour  nested_verlet_list<T> (skin 0.2 a, inner skin 0.02 a)
//   state      N spheres, diameters uniform in [0.9, 1.1] a, rho = 6/pi, random non-overlapping
//              start at phi = 0.05
// Reduced units: a = 1, kn = 1, the mean sphere's mass 1. make_simulation applies tau_ext from the
// dilute start, as the paper does; to jam the system first, make it with shear_stress_ratio = 0
// and call sim.ensemble().set_applied(p, tau) once it is jammed.
#pragma once

#include "gdem/contact/hooke.hpp"
#include "gdem/core/initial_state.hpp"
#include "gdem/core/simulation.hpp"
#include "gdem/ensemble/constant_stress.hpp"
#include "gdem/neighbour/nested_verlet_list.hpp"

#include <cstddef>
#include <cstdint>

namespace gdem::presets::srivastava2020 {

/// The paper's parameters (reduced units); every one may be changed.
template <scalar T = double>
struct parameters {
  std::size_t particles = 2000;        ///< N (the paper used ~1e4)
  std::uint64_t seed = 1;              ///< of the random initial packing
  T initial_volume_fraction = T(0.05); ///< phi of the dilute start
  T friction = T(0.3);                 ///< mu_s
  T pressure = T(1e-4);                ///< p_ext [kn/a]
  T shear_stress_ratio = T(0.5);       ///< tau_ext/p_ext
  T cell_frequency = T(2.2);           ///< w_g [sqrt(kn/m)], sets W_g
  T skin = T(0.2);                     ///< outer Verlet skin [a]
  T inner_skin = T(0.02);              ///< inner (touching) list skin [a]
  unsigned threads = 1;                ///< OpenMP threads (results do not depend on the count)
  std::size_t sort_every = 8;          ///< spatial sort every this many list builds (0: never)
};

template <scalar T = double>
using law = hooke<T>;
template <scalar T = double>
using ensemble = constant_stress<T>;
template <scalar T = double>
using neighbour = nested_verlet_list<T>;
/// The paper's simulation type.
template <scalar T = double>
using simulation = gdem::simulation<law<T>, ensemble<T>, neighbour<T>>;

/// The contact calibration at mu_s: tc, dt, gamma_n, gamma_t (docs/theory.md §1).
template <scalar T>
hooke_calibration<T> calibration(const parameters<T>& p) {
  return calibrate_hooke<T>(p.friction);
}

/// The applied stress and the cell mass W_g = N kn a^2 / w_g^2 for N particles.
template <scalar T>
stress_control<T> applied_stress(const parameters<T>& p) {
  return {.pressure = p.pressure,
          .shear_stress = p.shear_stress_ratio * p.pressure,
          .cell_mass = default_cell_mass<T>(p.particles, T(1), T(1), T(1), p.cell_frequency),
          .shear_rate = T(0)};
}

/// The integrator settings: the calibrated dt, threads and spatial sorting.
template <scalar T>
step_options<T> integrator_options(const parameters<T>& p) {
  step_options<T> o;
  o.dt = calibration(p).dt;
  o.threads = p.threads;
  o.sort_every = p.sort_every;
  return o;
}

/// The paper's system at its dilute start, with p_ext and tau_ext applied.
template <scalar T>
simulation<T> make_simulation(const parameters<T>& p) {
  auto [state, cell] = random_packing<T>(
      {.particles = p.particles, .volume_fraction = p.initial_volume_fraction, .seed = p.seed});
  return simulation<T>(std::move(state), std::move(cell), law<T>(to_hooke_params(calibration(p))),
                       ensemble<T>(applied_stress(p)), neighbour<T>(p.skin, p.inner_skin),
                       integrator_options(p));
}

} // namespace gdem::presets::srivastava2020
