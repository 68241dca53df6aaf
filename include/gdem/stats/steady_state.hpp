// gdem/stats/steady_state.hpp — where a run becomes statistically steady, judged from the drift of
// its series rather than from a fixed step count (docs/theory.md §6).
//
// Criterion (drift test) for a series x on [s, n): split it into two equal halves with means m1, m2
// and let se2 be the blocking standard error of the second half (gdem/stats/blocking.hpp). The
// tail is steady when
//     |m2 - m1| <= z sqrt(2) se2 and, with require_plateau, the second half's blocking found a
//     plateau (otherwise its correlation time is not resolved and se2 is only a lower bound), or
//     |m2 - m1| < tolerance + relative_tolerance |mean| (a drift declared acceptable, no error
//     needed; zero tolerances accept nothing).
// With the plateau rule of gdem/stats/blocking.hpp a half needs more than 64 tau_int samples
// (reliably a few hundred) before any start can pass. Under the steady hypothesis both halves
// have the same error; se2 stands for both because a transient left in the first half would inflate
// that half's own blocking error and hide itself. Each half needs at least min_samples samples.
// Power: a drift smaller than ~z sqrt(2) se2 over the tail is not seen; set tolerance or
// relative_tolerance to say what drift is acceptable rather than relying on the noise level.
// z = 2 by default: a steady series is then cut a little too late one time in twenty (cheap),
// while a transient leaves at most ~2 drift errors of bias in the first half (a 3-sigma rule let
// an exponential transient through at 3 relaxation times in the tests).
// steady_state_start returns the first candidate start s = k * step_fraction * n (k = 0, 1, ...,
// s <= max_discard_fraction * n) whose tail passes, or nullopt: the run is not (yet) steady.
// Shear: the slope of a shear strain g(t) is the shear rate, and its drift between the halves is
// the drift of the mean of the per-interval rates (g_{i+1} - g_i)/(t_{i+1} - t_i), so the same
// test is applied to those rates (rate i, i.e. interval [t_i, t_{i+1}], maps back to sample i).
// g comes from the continuous deformation gradient F (docs/theory.md §3), never a flipped cell
// tilt; at large strain F_xy itself is no such g (gdem::run::current_frame_shear).
// The combined test for a run (phi and F_xy) returns the later of the two starts.
// Which series a run's test watches is a property of its ensemble: those the ensemble leaves free
// (steady_signals). A fixed-volume, fixed-rate ensemble imposes phi and F_xy, so it watches the
// pressure and the shear stress; a stress ensemble watches phi and the slope of F_xy.
#pragma once

#include "gdem/stats/blocking.hpp"

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <optional>
#include <span>
#include <vector>

namespace gdem {

struct steady_state_options {
  double z = 2.0;                    ///< drift threshold in standard errors of the drift
  double tolerance = 0.0;            ///< drift always accepted below this (series units)
  double relative_tolerance = 0.0;   ///< ... or below this fraction of |mean|
  double step_fraction = 0.05;       ///< spacing of candidate starts, fraction of the series
  double max_discard_fraction = 0.5; ///< latest candidate start, fraction of the series
  bool require_plateau = true;       ///< the second half must have a blocking plateau
  std::size_t min_samples = 64;      ///< per half
  blocking_options blocking{};
};

template <scalar T = double>
struct drift_result {
  T mean_first = 0, mean_second = 0;   ///< means of the two halves
  T drift = 0;                         ///< mean_second - mean_first
  T drift_error = 0;                   ///< sqrt(2) se2, the error of the drift if steady
  T first_error = 0, second_error = 0; ///< blocking errors of the halves' means (se1, se2)
  bool plateau_first = false, plateau_second = false;
  bool steady = false;
};

/// The drift test on the whole of x (header comment).
template <scalar_series R, scalar T = series_scalar_t<R>>
drift_result<T> test_drift(const R& x, const steady_state_options& opt = {}) {
  const std::span<const T> all(std::ranges::data(x), std::ranges::size(x));
  drift_result<T> d;
  const std::size_t half = all.size() / 2;
  if (half < std::max<std::size_t>(opt.min_samples, 2))
    return d; // too short to judge
  // With an odd length the middle sample is left out, so both halves have the same length.
  const auto first = block_average(all.subspan(0, half), opt.blocking);
  const auto second = block_average(all.subspan(all.size() - half, half), opt.blocking);
  d.mean_first = first.mean;
  d.mean_second = second.mean;
  d.drift = second.mean - first.mean;
  d.first_error = first.std_error;
  d.second_error = second.std_error;
  d.drift_error = std::sqrt(T(2)) * second.std_error;
  d.plateau_first = first.plateau_found;
  d.plateau_second = second.plateau_found;
  const T mean = T(0.5) * (first.mean + second.mean);
  const T ad = std::abs(d.drift);
  const bool within_noise = ad <= T(opt.z) * d.drift_error;
  const bool tolerated = ad < T(opt.tolerance) + T(opt.relative_tolerance) * std::abs(mean);
  d.steady = tolerated || (within_noise && (!opt.require_plateau || d.plateau_second));
  return d;
}

/// First index from which x is steady, or nullopt (header comment).
template <scalar_series R, scalar T = series_scalar_t<R>>
std::optional<std::size_t> steady_state_start(const R& x, const steady_state_options& opt = {}) {
  detail::require(opt.step_fraction > 0.0 && opt.step_fraction <= 1.0, "steady_state.step_fraction",
                  "must be in (0, 1]");
  detail::require(opt.max_discard_fraction >= 0.0 && opt.max_discard_fraction < 1.0,
                  "steady_state.max_discard_fraction", "must be in [0, 1)");
  const std::span<const T> all(std::ranges::data(x), std::ranges::size(x));
  const std::size_t n = all.size();
  const double last = opt.max_discard_fraction * double(n);
  for (std::size_t k = 0;; ++k) {
    const double start_d = double(k) * opt.step_fraction * double(n);
    if (start_d > last + 1e-9)
      break;
    const auto start = static_cast<std::size_t>(start_d);
    if (start >= n)
      break;
    if (test_drift(all.subspan(start), opt).steady)
      return start;
  }
  return std::nullopt;
}

/// Per-interval rates (f_{i+1} - f_i)/(t_{i+1} - t_i); t strictly increasing, same length as f.
template <scalar_series R1, scalar_series R2, scalar T = series_scalar_t<R1>>
requires std::same_as<T, series_scalar_t<R2>> std::vector<T> interval_rates(const R1& t_range,
                                                                            const R2& f_range) {
  const std::span<const T> t(std::ranges::data(t_range), std::ranges::size(t_range));
  const std::span<const T> f(std::ranges::data(f_range), std::ranges::size(f_range));
  detail::require(t.size() == f.size(), "steady_state", "t and F_xy must have the same length");
  std::vector<T> rates;
  if (t.size() < 2)
    return rates;
  rates.reserve(t.size() - 1);
  for (std::size_t i = 0; i + 1 < t.size(); ++i) {
    const T dt = t[i + 1] - t[i];
    detail::require(dt > T(0), "steady_state", "sample times must be strictly increasing");
    rates.push_back((f[i + 1] - f[i]) / dt);
  }
  return rates;
}

/// First sample index from which the slope of F_xy(t) (the shear rate) has no significant drift.
template <scalar_series R1, scalar_series R2>
std::optional<std::size_t> steady_state_start_from_strain(const R1& t, const R2& f_xy,
                                                          const steady_state_options& opt = {}) {
  return steady_state_start(interval_rates(t, f_xy), opt);
}

/// The run-level test: phi and the slope of F_xy, sampled at the same times t. Returns the later
/// of the two starts, or nullopt if either series never becomes steady.
template <scalar_series R1, scalar_series R2, scalar_series R3>
std::optional<std::size_t> steady_state_start(const R1& phi, const R2& t, const R3& f_xy,
                                              const steady_state_options& opt = {}) {
  detail::require(std::ranges::size(phi) == std::ranges::size(t), "steady_state",
                  "phi and t must have the same length");
  const auto a = steady_state_start(phi, opt);
  const auto b = steady_state_start_from_strain(t, f_xy, opt);
  if (!a || !b)
    return std::nullopt;
  return std::max(*a, *b);
}

/// The series a run's steady-state test watches (header comment).
struct steady_signals {
  bool phi = false, shear_rate = false, pressure = false, shear_stress = false;
};
/// Stress imposed, phi and the shear rate free (constant_stress, per_component_stress).
inline constexpr steady_signals stress_controlled_signals{true, true, false, false};
/// Pressure and shear rate imposed, phi and the shear stress free (pressure_shear_rate).
inline constexpr steady_signals pressure_rate_signals{true, false, false, true};
/// Volume and shear rate imposed, the stress free (constant_volume, fixed_cell).
inline constexpr steady_signals fixed_volume_signals{false, false, true, true};

/// A run's series, sampled at the same times t; a series the signals do not watch may be empty.
/// f_xy is a shear strain whose slope is the shear rate: F_xy at small strain, the current-frame
/// shear of gdem::run::current_frame_shear at any strain.
template <scalar T = double>
struct run_series {
  std::span<const T> t, phi, f_xy, pressure, shear_stress;
};

/// The run-level test over the watched series: the latest of their starts, or nullopt if any
/// watched series never becomes steady (or none is watched).
template <scalar T>
std::optional<std::size_t> steady_state_start(const run_series<T>& s, const steady_signals& w,
                                              const steady_state_options& opt = {}) {
  std::optional<std::size_t> start;
  bool ok = w.phi || w.shear_rate || w.pressure || w.shear_stress;
  auto watch = [&](bool on, const std::optional<std::size_t>& k) {
    if (!on)
      return;
    ok = ok && k.has_value();
    if (k)
      start = std::max(start.value_or(0), *k);
  };
  watch(w.phi, w.phi ? steady_state_start(s.phi, opt) : std::nullopt);
  watch(w.shear_rate,
        w.shear_rate ? steady_state_start_from_strain(s.t, s.f_xy, opt) : std::nullopt);
  watch(w.pressure, w.pressure ? steady_state_start(s.pressure, opt) : std::nullopt);
  watch(w.shear_stress, w.shear_stress ? steady_state_start(s.shear_stress, opt) : std::nullopt);
  return ok ? start : std::nullopt;
}

} // namespace gdem
