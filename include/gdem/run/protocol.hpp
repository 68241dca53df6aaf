// gdem/run/protocol.hpp — preparation protocols (docs/theory.md §4, "Preparation"), generic in
// the simulation type; the caller measures, records and checkpoints through callables.
//
// jammed_test: over the last `window` samples, mean p within p_tolerance of p_ext, phi drifting
// by less than phi_drift (relative) between the window's halves, and the rms velocity
// sqrt(2 E_kin / (N m)) below velocity_bound sqrt(p_ext / rho).
//
// compress_until_jammed(sim, window, test, from, max_steps, sample_every, observe, after_step)
// steps a stress-controlled simulation (p_ext applied, tau = 0) from its step `from` of the
// protocol until the test passes or max_steps: after step k it calls observe(sim, k) when k is a
// multiple of sample_every, pushes the returned sample into `window` (kept at test.window
// samples; the caller owns it, so a checkpoint can keep it) and evaluates the test; then it calls
// after_step(sim, k, sample or nullptr, jammed). An exception from a callable ends the protocol
// at that step.
//
// Compression to a volume fraction: phi(t) = phi0 exp(3 r t) under an imposed isotropic rate
// L = -r I; compression_steps gives the step count that reaches phi_target at `rate`,
// compression_rate the rate that lands exactly after the remaining steps; compress_and_relax steps
// the compression, sets L = 0 after its last step and relaxes, with the same observe/after_step
// calls.
#pragma once

#include "gdem/core/linalg.hpp"
#include "gdem/core/types.hpp"
#include "gdem/run/thermo.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <deque>
#include <utility>

namespace gdem::run {

/// The jammed test of a stress-controlled compression (header comment).
struct jammed_test {
  std::size_t window = 20; ///< samples the test looks at
  double p_ext = 1, density = 1;
  std::size_t particles = 1;
  double mean_mass = 1; ///< mass of a sphere of the mean diameter
  double p_tolerance = 0.05, phi_drift = 2e-3, velocity_bound = 0.1;

  /// Whether the last `window` samples of `s` pass (false with fewer samples).
  [[nodiscard]] bool operator()(const std::deque<thermo_sample>& s) const {
    if (s.size() < window)
      return false;
    const std::size_t a = s.size() - window, m = a + window / 2;
    double p = 0, phi1 = 0, phi2 = 0, ek = 0;
    for (std::size_t k = a; k < s.size(); ++k) {
      p += s[k].p;
      ek += s[k].e_kin;
      (k < m ? phi1 : phi2) += s[k].phi;
    }
    p /= double(window);
    ek /= double(window);
    phi1 /= double(m - a);
    phi2 /= double(s.size() - m);
    const double v_rms = std::sqrt(2 * ek / (double(particles) * mean_mass));
    return std::abs(p / p_ext - 1) < p_tolerance && std::abs(phi2 / phi1 - 1) < phi_drift &&
           v_rms < velocity_bound * std::sqrt(p_ext / density);
  }
};

/// Where a preparation stopped.
struct preparation_outcome {
  std::uint64_t steps = 0; ///< protocol steps done in all (from the start of the protocol)
  bool jammed = false;     ///< the jammed test passed (compress_until_jammed)
};

/// Compress until jammed or max_steps protocol steps (header comment).
template <class Sim, class Observe, class After>
preparation_outcome compress_until_jammed(Sim& sim, std::deque<thermo_sample>& window,
                                          const jammed_test& test, std::uint64_t from,
                                          std::uint64_t max_steps, std::uint64_t sample_every,
                                          Observe&& observe, After&& after_step) {
  detail::require(sample_every > 0, "sample_every", "must be > 0 steps");
  preparation_outcome out{from, false};
  std::uint64_t& k = out.steps;
  while (k < max_steps && !out.jammed) {
    sim.step();
    ++k;
    if (k % sample_every == 0) {
      window.push_back(observe(std::as_const(sim), k));
      if (window.size() > test.window)
        window.pop_front();
      out.jammed = test(window);
      after_step(std::as_const(sim), k, &window.back(), out.jammed);
    } else {
      after_step(std::as_const(sim), k, static_cast<const thermo_sample*>(nullptr), false);
    }
  }
  return out;
}

/// Steps of a compression from phi_start to phi_target at isotropic rate `rate` (ceil).
template <scalar T>
[[nodiscard]] std::uint64_t compression_steps(T phi_start, T phi_target, T rate, T dt) {
  return static_cast<std::uint64_t>(std::ceil(std::log(phi_target / phi_start) / (3 * rate * dt)));
}

/// The rate that reaches phi_target from phi_start after steps - done steps (0 when none left).
template <scalar T>
[[nodiscard]] T compression_rate(T phi_start, T phi_target, std::uint64_t steps, std::uint64_t done,
                                 T dt) {
  return done < steps ? std::log(phi_target / phi_start) / (3 * T(steps - done) * dt) : T(0);
}

/// Protocol steps from+1 .. compress + relax of a simulation under imposed_rate (the caller's
/// rate): L is set to 0 before step compress + 1 (header comment).
template <class Sim, class Observe, class After>
preparation_outcome compress_and_relax(Sim& sim, std::uint64_t from, std::uint64_t compress,
                                       std::uint64_t relax, std::uint64_t sample_every,
                                       Observe&& observe, After&& after_step) {
  using T = typename Sim::scalar_type;
  detail::require(sample_every > 0, "sample_every", "must be > 0 steps");
  for (std::uint64_t k = from + 1; k <= compress + relax; ++k) {
    if (k == compress + 1)
      sim.ensemble().set_velocity_gradient(mat3<T>::Zero());
    sim.step();
    if (k % sample_every == 0) {
      const thermo_sample s = observe(std::as_const(sim), k);
      after_step(std::as_const(sim), k, &s, false);
    } else {
      after_step(std::as_const(sim), k, static_cast<const thermo_sample*>(nullptr), false);
    }
  }
  return {std::max(from, compress + relax), false};
}

} // namespace gdem::run
