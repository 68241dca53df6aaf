// Flyvbjerg–Petersen blocking, combining realisations, steady-state detection (docs/theory.md
// §6).
#include <gdem/stats/blocking.hpp>
#include <gdem/stats/steady_state.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <vector>

namespace {
// Stationary AR(1): x_t = phi x_{t-1} + e_t, e ~ N(0, 1), started from the stationary law.
std::vector<double> ar1(std::size_t n, double phi, std::uint64_t seed, double mean = 0.0) {
  std::mt19937_64 g(seed);
  std::normal_distribution<double> nd;
  std::vector<double> x(n);
  double v = nd(g) / std::sqrt(1.0 - phi * phi);
  for (auto& xi : x) {
    xi = mean + v;
    v = phi * v + nd(g);
  }
  return x;
}

// Exact standard error of the mean of n samples of that process:
// Var = sigma_x^2/n [1 + 2 sum_{k=1}^{n-1} (1 - k/n) phi^k], sigma_x^2 = 1/(1 - phi^2).
double ar1_exact_sem(std::size_t n, double phi) {
  double sum = 0.0, pk = 1.0;
  for (std::size_t k = 1; k < n; ++k) {
    pk *= phi;
    if (pk < 1e-300)
      break;
    sum += (1.0 - double(k) / double(n)) * pk;
  }
  return std::sqrt((1.0 + 2.0 * sum) / (1.0 - phi * phi) / double(n));
}
} // namespace

TEST_CASE("blocking levels: pair averaging, block sizes, level-0 estimate") {
  const std::vector<double> x{1, 2, 3, 4, 5, 6, 7};
  const auto r = gdem::block_average(x);
  CHECK(r.mean == doctest::Approx(4.0));
  REQUIRE(r.levels.size() == 2); // 7 values, then 3 pair means (the odd 7th dropped)
  CHECK(r.levels[0].block_size == 1);
  CHECK(r.levels[0].n_blocks == 7);
  CHECK(r.levels[1].block_size == 2);
  CHECK(r.levels[1].n_blocks == 3);
  // level 0: c0 = biased variance = 4, s = sqrt(4/6)
  CHECK(r.levels[0].variance == doctest::Approx(4.0));
  CHECK(r.levels[0].std_error == doctest::Approx(std::sqrt(4.0 / 6.0)));
  CHECK(r.levels[0].std_error_error == doctest::Approx(std::sqrt(4.0 / 6.0) / std::sqrt(12.0)));
  // level 1 values 1.5, 3.5, 5.5: c0 = 8/3
  CHECK(r.levels[1].variance == doctest::Approx(8.0 / 3.0));
  CHECK_FALSE(r.plateau_found); // far too short
}

TEST_CASE("blocking: white noise gives sigma/sqrt(n)") {
  const std::size_t n = 1 << 16;
  const double sigma = 2.0;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    std::mt19937_64 g(seed);
    std::normal_distribution<double> nd(5.0, sigma);
    std::vector<double> x(n);
    for (auto& v : x)
      v = nd(g);
    const auto r = gdem::block_average(x);
    const double expected = sigma / std::sqrt(double(n));
    MESSAGE("white noise: blocking " << r.std_error << " +- " << r.std_error_error << " vs "
                                     << expected << " (level " << r.plateau_level << ")");
    CHECK(r.plateau_found);
    CHECK(r.std_error == doctest::Approx(expected).epsilon(0.10));
    CHECK(std::abs(r.std_error - expected) < 4.0 * r.std_error_error);
    CHECK(r.mean == doctest::Approx(5.0).epsilon(4.0 * expected / 5.0));
  }
}

TEST_CASE("blocking: AR(1) recovers the exact standard error of the mean within 10%") {
  const std::size_t n = 1 << 20;
  for (const double phi : {0.5, 0.9, 0.97}) {
    const double exact = ar1_exact_sem(n, phi);
    const double naive = 1.0 / std::sqrt((1.0 - phi * phi) * double(n));
    for (std::uint64_t seed : {11u, 12u, 13u}) {
      CAPTURE(phi);
      CAPTURE(seed);
      const auto r = gdem::block_average(ar1(n, phi, seed));
      MESSAGE("AR(1) phi = " << phi << ": blocking " << r.std_error << " +- " << r.std_error_error
                             << ", exact " << exact << ", naive " << naive << ", block "
                             << r.levels[r.plateau_level].block_size);
      CHECK(r.plateau_found);
      CHECK(r.std_error == doctest::Approx(exact).epsilon(0.10));
      CHECK(r.std_error > 1.5 * naive); // the correlation is really there and is resolved
    }
  }
}

TEST_CASE("blocking: AR(1) with tau_int = 20 samples needs a few hundred tau_int for a plateau") {
  // phi = exp(-1/20): tau_int = (1 + phi)/(2 (1 - phi)) = 20.0 samples, g = 2 tau_int = 40. The
  // Lee level with >= 8 blocks needs n > 32 g; with the power-of-two grid and the noise of s_k a
  // plateau is found in most runs of 200 tau_int and in all of 400 tau_int.
  const double phi = std::exp(-1.0 / 20.0);
  int found_4000 = 0, found_8000 = 0, within = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    CAPTURE(seed);
    CHECK_FALSE(gdem::block_average(ar1(200, phi, seed)).plateau_found);
    CHECK_FALSE(gdem::block_average(ar1(1000, phi, seed)).plateau_found);
    found_4000 += gdem::block_average(ar1(4000, phi, seed)).plateau_found;
    const auto r = gdem::block_average(ar1(8000, phi, seed));
    found_8000 += r.plateau_found;
    CHECK(r.levels[r.plateau_level].n_blocks >= 8);
    within += std::abs(r.std_error - ar1_exact_sem(8000, phi)) <= 2.0 * r.std_error_error;
  }
  MESSAGE("tau_int = 20: plateau in " << found_4000 << " of 20 runs of 4000 samples, " << found_8000
                                      << " of 20 of 8000 (" << within
                                      << " within 2 e_k of the exact error)");
  CHECK(found_4000 >= 10);
  CHECK(found_8000 == 20);
  CHECK(within >= 18);
}

TEST_CASE("blocking: a later level rising above the chosen one refuses the plateau") {
  // White noise (a plateau from level 0) plus a slow square wave of period n/2 samples, which
  // leaves the fine levels alone and lifts the levels of n/16 samples and more.
  const std::size_t n = 1 << 14;
  std::mt19937_64 g(5);
  std::normal_distribution<double> nd;
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i)
    x[i] = nd(g);
  CHECK(gdem::block_average(x).plateau_found);
  for (std::size_t i = 0; i < n; ++i)
    x[i] += ((i / (n / 4)) % 2 == 0 ? 0.05 : -0.05);
  const auto r = gdem::block_average(x);
  CHECK_FALSE(r.plateau_found);
  CHECK(r.std_error > 2.0 * r.levels[0].std_error);
}

TEST_CASE("blocking flags series without a plateau") {
  SUBCASE("random walk") {
    std::mt19937_64 g(21);
    std::normal_distribution<double> nd;
    std::vector<double> x(1 << 16);
    double v = 0;
    for (auto& xi : x)
      xi = (v += nd(g));
    CHECK_FALSE(gdem::block_average(x).plateau_found);
  }
  SUBCASE("correlation time comparable to the series") {
    CHECK_FALSE(gdem::block_average(ar1(1 << 14, 0.9995, 22)).plateau_found);
  }
  SUBCASE("the same process, long enough, has one") {
    CHECK(gdem::block_average(ar1(1 << 22, 0.99, 23)).plateau_found);
  }
}

TEST_CASE("blocking edge cases") {
  CHECK(std::isnan(gdem::block_average(std::vector<double>{}).mean));
  const auto one = gdem::block_average(std::vector<double>{3.0});
  CHECK(one.mean == 3.0);
  CHECK(std::isnan(one.std_error));
  const auto flat = gdem::block_average(std::vector<double>(1000, 0.25));
  CHECK(flat.std_error == 0.0);
  CHECK(flat.plateau_found);
  // constant to rounding, drifting in its last bits (phi at constant volume): a plateau
  std::vector<double> ulps(1 << 14, 0.58412);
  for (std::size_t i = 1; i < ulps.size(); ++i)
    ulps[i] = i % 64 < 32 ? std::nextafter(ulps[i - 1], 1.0) : std::nextafter(ulps[i - 1], 0.0);
  const auto fixed = gdem::block_average(ulps);
  CHECK(fixed.plateau_found);
  CHECK(fixed.std_error < 1e-15);
  // a drift of 1e-12 (far above rounding) is still a drift: no plateau
  std::vector<double> ramp(1 << 14);
  for (std::size_t i = 0; i < ramp.size(); ++i)
    ramp[i] = 0.58412 * (1 + 1e-12 * double(i) / double(ramp.size()));
  CHECK(!gdem::block_average(ramp).plateau_found);
  // float series accumulate in double
  std::vector<float> xf(1 << 14);
  std::mt19937_64 g(2);
  std::normal_distribution<float> nd(100.0f, 1.0f);
  for (auto& v : xf)
    v = nd(g);
  const auto rf = gdem::block_average(xf);
  CHECK(rf.std_error == doctest::Approx(1.0 / 128.0).epsilon(0.15));
}

TEST_CASE("combining realisations") {
  SUBCASE("by hand") {
    const auto c = gdem::combine_realisations(std::vector<double>{1, 2, 3},
                                              std::vector<double>{0.1, 0.1, 0.1});
    CHECK(c.n_runs == 3);
    CHECK(c.mean == doctest::Approx(2.0));
    CHECK(c.std_error_between == doctest::Approx(1.0 / std::sqrt(3.0)));
    CHECK(c.std_error_within == doctest::Approx(std::sqrt(0.03) / 3.0));
    CHECK(c.std_error == doctest::Approx(1.0 / std::sqrt(3.0)));
    CHECK_THROWS_AS(gdem::combine_realisations(std::vector<double>{1, 2}, std::vector<double>{1}),
                    gdem::parameter_error);
  }
  SUBCASE("three AR(1) runs: error of the combined mean is exact/sqrt(3)") {
    const std::size_t n = 1 << 18;
    const double phi = 0.9;
    std::vector<gdem::blocking_result<double>> runs;
    for (std::uint64_t s : {31u, 32u, 33u})
      runs.push_back(gdem::block_average(ar1(n, phi, s, 0.5)));
    const auto c = gdem::combine_realisations(runs);
    const double exact = ar1_exact_sem(n, phi) / std::sqrt(3.0);
    MESSAGE("combined: within " << c.std_error_within << ", between " << c.std_error_between
                                << ", exact " << exact);
    CHECK(c.all_plateaus);
    CHECK(c.std_error_within == doctest::Approx(exact).epsilon(0.10));
    CHECK(c.std_error >= c.std_error_within);
    CHECK(std::abs(c.mean - 0.5) < 4.0 * exact);
  }
}

// ---- steady state ------------------------------------------------------------------------------

TEST_CASE("steady state: stationary series are steady from the start (z = 2: ~95%)") {
  int at_zero = 0, found = 0;
  const int trials = 40;
  for (int k = 0; k < trials; ++k) {
    const auto s = gdem::steady_state_start(ar1(1 << 14, 0.8, 100 + std::uint64_t(k), 0.55));
    found += s.has_value();
    at_zero += s.has_value() && *s == 0;
  }
  MESSAGE("stationary AR(1): steady from 0 in " << at_zero << " of " << trials);
  CHECK(found == trials);
  CHECK(at_zero >= 34);
}

TEST_CASE("steady state needs halves of a few hundred correlation times") {
  // tau_int = 20 samples: halves of at most 500 samples (25 tau_int) never resolve the error, so
  // the drift test cannot certify; halves of 8000 (400 tau_int) are certified from the start.
  const double phi = std::exp(-1.0 / 20.0);
  int short_steady = 0, long_steady = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    short_steady += gdem::steady_state_start(ar1(1000, phi, 300 + seed, 0.55)).has_value();
    const auto s = gdem::steady_state_start(ar1(16000, phi, 300 + seed, 0.55));
    long_steady += s.has_value() && *s == 0;
  }
  MESSAGE("tau_int = 20: certified in " << short_steady << " of 20 runs of 1000 samples, from 0 in "
                                        << long_steady << " of 20 runs of 16000");
  CHECK(short_steady == 0);
  CHECK(long_steady >= 17);
}

TEST_CASE("steady state: an exponential transient is cut off, a trend is never steady") {
  const std::size_t n = 40000;
  const double tau = 2000.0;
  auto noise = ar1(n, 0.8, 42);
  std::vector<double> phi(n);
  for (std::size_t i = 0; i < n; ++i)
    phi[i] = 0.55 - 0.05 * std::exp(-double(i) / tau) + 0.002 * noise[i];
  const auto s = gdem::steady_state_start(phi);
  REQUIRE(s.has_value());
  MESSAGE("transient tau = " << tau << ": steady from sample " << *s);
  // at 2 tau the transient (still 7e-3 at the start) biases the first half by ~7 drift errors
  CHECK(*s > std::size_t(2 * tau));
  CHECK(*s <= n / 2);
  // what is left of the transient in the kept tail is within its noise
  const auto tail = gdem::block_average(std::span<const double>(phi).subspan(*s));
  const double bias = 0.05 * tau / double(n - *s) * std::exp(-double(*s) / tau);
  MESSAGE("residual transient in the tail mean " << bias << ", tail standard error "
                                                 << tail.std_error);
  CHECK(bias < 1.5 * tail.std_error);
  CHECK(std::abs(tail.mean - 0.55) < 3.0 * tail.std_error);

  std::vector<double> trend(n);
  for (std::size_t i = 0; i < n; ++i)
    trend[i] = 0.55 + 5e-3 * double(i) / double(n) + 0.002 * noise[i];
  CHECK_FALSE(gdem::steady_state_start(trend).has_value());
  const auto d = gdem::test_drift(trend);
  CHECK(d.drift == doctest::Approx(2.5e-3).epsilon(0.1));
  CHECK_FALSE(d.steady);
  // an explicit tolerance accepts the same drift
  gdem::steady_state_options loose;
  loose.tolerance = 3e-3;
  CHECK(gdem::steady_state_start(trend, loose) == std::optional<std::size_t>(0));
}

TEST_CASE("steady state from the slope of F_xy, and the combined phi + F_xy test") {
  const std::size_t n = 40000;
  const double dt = 0.5, tau = 3000.0; // tau in samples
  auto noise = ar1(n, 0.7, 43);
  std::vector<double> t(n), f(n), phi(n);
  double fx = 0;
  for (std::size_t i = 0; i < n; ++i) {
    t[i] = dt * double(i);
    f[i] = fx;
    // shear rate ramps up to 1e-3 with time constant tau, plus noise
    const double rate = 1e-3 * (1.0 - std::exp(-double(i) / tau)) + 2e-4 * noise[i];
    fx += rate * dt;
    phi[i] = 0.55 + 0.001 * noise[(i * 7919) % n]; // steady from the start
  }
  const auto s_rate = gdem::steady_state_start_from_strain(t, f);
  REQUIRE(s_rate.has_value());
  MESSAGE("F_xy slope steady from sample " << *s_rate);
  CHECK(*s_rate > std::size_t(2 * tau));
  const auto s_phi = gdem::steady_state_start(phi);
  REQUIRE(s_phi.has_value());
  CHECK(*s_phi == 0);
  CHECK(gdem::steady_state_start(phi, t, f) == s_rate);

  // constant rate: steady from 0; accelerating without bound: never
  std::vector<double> f_const(n), f_acc(n);
  double fc = 0, fa = 0;
  for (std::size_t i = 0; i < n; ++i) {
    f_const[i] = fc;
    f_acc[i] = fa;
    fc += (1e-3 + 2e-4 * noise[i]) * dt;
    fa += (1e-3 * double(i) / double(n) + 2e-4 * noise[i]) * dt;
  }
  CHECK(gdem::steady_state_start_from_strain(t, f_const) == std::optional<std::size_t>(0));
  CHECK_FALSE(gdem::steady_state_start_from_strain(t, f_acc).has_value());
  CHECK_THROWS_AS(gdem::interval_rates(std::vector<double>{0, 0}, std::vector<double>{1, 2}),
                  gdem::parameter_error);
}
