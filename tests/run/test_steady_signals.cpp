// The steady-state test watches the series the ensemble leaves free (docs/theory.md §6).
#include <gdem/stats/steady_state.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace {

/// Unit-variance AR(1) noise with lag-one correlation a.
std::vector<double> correlated_noise(std::size_t n, double a, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g;
  std::vector<double> x(n);
  double v = g(rng);
  for (auto& xi : x) {
    v = a * v + std::sqrt(1 - a * a) * g(rng);
    xi = v;
  }
  return x;
}

/// A constant_volume run: phi and the shear rate imposed, p and sigma_xy fluctuating around
/// means that move by `drift` (relative) over the run.
struct volume_run {
  std::vector<double> t, phi, f_xy, p, sxy;
  explicit volume_run(double drift, std::size_t n = 20000) {
    const auto a = correlated_noise(n, 0.9, 7), b = correlated_noise(n, 0.9, 11);
    for (std::size_t i = 0; i < n; ++i) {
      const double x = double(i) / double(n);
      t.push_back(0.5 * double(i));
      phi.push_back(0.58);
      f_xy.push_back(2e-4 * t.back());
      p.push_back(1e-4 * (1 + drift * x + 0.05 * a[i]));
      sxy.push_back(-3e-5 * (1 + drift * x + 0.05 * b[i]));
    }
  }
  gdem::run_series<double> series() const { return {t, phi, f_xy, p, sxy}; }
};

} // namespace

TEST_CASE("constant_volume: a stationary stress is certified, a drifting one is not") {
  const volume_run steady(0.0);
  const auto s = gdem::steady_state_start(steady.series(), gdem::fixed_volume_signals);
  REQUIRE(s.has_value());
  CHECK(*s == 0);
  // Watching the imposed phi and shear rate never certifies this run.
  CHECK_FALSE(gdem::steady_state_start(steady.series(), gdem::stress_controlled_signals));
  CHECK_FALSE(gdem::steady_state_start(steady.series(), gdem::steady_signals{false, true}));

  const volume_run drifting(0.3);
  CHECK_FALSE(gdem::steady_state_start(drifting.series(), gdem::fixed_volume_signals));
}

TEST_CASE("the run-level start is the latest of the watched series' starts") {
  volume_run r(0.0);
  const std::size_t n = r.t.size();
  // The shear stress relaxes from twice its mean over the first ~20% of the run.
  for (std::size_t i = 0; i < n; ++i)
    r.sxy[i] += -3e-5 * std::exp(-double(i) / (0.04 * double(n)));
  const auto p_only =
      gdem::steady_state_start(r.series(), gdem::steady_signals{false, false, true, false});
  const auto s_only =
      gdem::steady_state_start(r.series(), gdem::steady_signals{false, false, false, true});
  REQUIRE(p_only.has_value());
  REQUIRE(s_only.has_value());
  CHECK(*p_only == 0);
  CHECK(*s_only > 0);
  CHECK(gdem::steady_state_start(r.series(), gdem::fixed_volume_signals) == s_only);
  // Nothing watched: nothing certified.
  CHECK_FALSE(gdem::steady_state_start(r.series(), gdem::steady_signals{}));
}
