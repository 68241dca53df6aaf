// Weighted nonlinear least squares of the four rheological power laws (docs/theory.md §7).
#include <gdem/fit/power_law.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

using gdem::power_law_parameters;
using gdem::rheology_law;

namespace {
struct law_case {
  rheology_law law;
  power_law_parameters<double> truth;
  double sigma; // noise on y
};

// mu_s = 0.3-like parameters (docs/theory.md §7); mu2_0 and the exponents from the quoted ranges.
const law_case cases[] = {
    {rheology_law::mu1, {0.33, 0.573, 0.70}, 0.004},
    {rheology_law::mu2, {0.06, 0.398, 0.36}, 0.004},
    {rheology_law::mu3, {0.0, 0.151, 0.75}, 0.001},
    {rheology_law::phi, {0.59, 0.230, 0.92}, 0.001},
};

std::vector<double> log_spaced(double lo, double hi, std::size_t n) {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i)
    v[i] = lo * std::pow(hi / lo, double(i) / double(n - 1));
  return v;
}

struct synthetic {
  std::vector<double> inertial, y, sigma;
};

synthetic make_data(const law_case& c, std::mt19937_64& g, std::size_t n = 24) {
  synthetic d;
  d.inertial = log_spaced(1e-3, 0.5, n);
  std::normal_distribution<double> nd;
  for (double i : d.inertial) {
    d.y.push_back(gdem::evaluate_law(c.law, c.truth, i) + c.sigma * nd(g));
    d.sigma.push_back(c.sigma);
  }
  return d;
}

gdem::power_law_fit<double> fit(const law_case& c, const synthetic& d) {
  return gdem::fit_power_law<double>(c.law, d.inertial, d.y, d.sigma);
}

std::array<double, 3> as_array(const power_law_parameters<double>& p) {
  return {p.offset, p.amplitude, p.exponent};
}
} // namespace

TEST_CASE("noise-free data: every law is recovered to round-off") {
  for (const auto& c : cases) {
    const std::string name = gdem::form_of(c.law).name;
    CAPTURE(name);
    std::vector<double> inertial = log_spaced(1e-3, 0.5, 12), y;
    for (double i : inertial)
      y.push_back(gdem::evaluate_law(c.law, c.truth, i));
    const auto r = gdem::fit_power_law(c.law, inertial, y);
    CHECK(r.converged);
    CHECK(r.value.offset == doctest::Approx(c.truth.offset).epsilon(1e-8));
    CHECK(r.value.amplitude == doctest::Approx(c.truth.amplitude).epsilon(1e-8));
    CHECK(r.value.exponent == doctest::Approx(c.truth.exponent).epsilon(1e-8));
    CHECK(r.dof == (c.law == rheology_law::mu3 ? 10u : 9u));
  }
}

TEST_CASE("noisy synthetic data: parameters within 3 standard errors, sensible chi^2") {
  std::mt19937_64 g(2024);
  for (const auto& c : cases) {
    const std::string name = gdem::form_of(c.law).name;
    CAPTURE(name);
    const auto d = make_data(c, g);
    const auto r = fit(c, d);
    MESSAGE(name << ": offset " << r.value.offset << " +- " << r.std_error.offset << ", A "
                 << r.value.amplitude << " +- " << r.std_error.amplitude << ", alpha "
                 << r.value.exponent << " +- " << r.std_error.exponent << ", chi2/dof "
                 << r.reduced_chi2);
    CHECK(r.converged);
    const auto v = as_array(r.value), e = as_array(r.std_error), t = as_array(c.truth);
    for (int k = (c.law == rheology_law::mu3 ? 1 : 0); k < 3; ++k) {
      CAPTURE(k);
      CHECK(e[k] > 0.0);
      CHECK(std::abs(v[k] - t[k]) < 3.0 * e[k]);
    }
    CHECK(r.reduced_chi2 > 0.3);
    CHECK(r.reduced_chi2 < 2.0);
    // the covariance is symmetric positive definite with the errors on its diagonal
    CHECK((r.covariance - r.covariance.transpose()).norm() < 1e-12 * r.covariance.norm());
    const int o = c.law == rheology_law::mu3 ? 1 : 0;
    CHECK(std::sqrt(r.covariance(2, 2)) == doctest::Approx(e[2]));
    CHECK(r.covariance.bottomRightCorner(3 - o, 3 - o).llt().info() == Eigen::Success);
  }
}

TEST_CASE("the standard errors are honest: ~68% of repeated fits fall within one error") {
  for (const auto& c : cases) {
    const std::string name = gdem::form_of(c.law).name;
    CAPTURE(name);
    std::mt19937_64 g(77);
    const int trials = 200;
    std::array<int, 3> inside{0, 0, 0};
    for (int trial = 0; trial < trials; ++trial) {
      const auto r = fit(c, make_data(c, g));
      REQUIRE(r.converged);
      const auto v = as_array(r.value), e = as_array(r.std_error), t = as_array(c.truth);
      for (int k = 0; k < 3; ++k)
        inside[k] += std::abs(v[k] - t[k]) < e[k];
    }
    for (int k = (c.law == rheology_law::mu3 ? 1 : 0); k < 3; ++k) {
      CAPTURE(k);
      const double frac = double(inside[k]) / trials;
      MESSAGE(name << " parameter " << k << ": " << frac << " of fits within 1 sigma");
      CHECK(frac > 0.58);
      CHECK(frac < 0.78);
    }
  }
}

TEST_CASE("errors in I enter by effective variance") {
  const law_case c{rheology_law::mu1, {0.33, 0.573, 0.70}, 0.002};
  std::mt19937_64 g(5);
  std::normal_distribution<double> nd;
  const auto inertial = log_spaced(5e-3, 0.5, 30);
  std::vector<double> i_obs, y, sy, si;
  for (double i : inertial) {
    const double s_i = 0.03 * i; // 3% error in I
    i_obs.push_back(i + s_i * nd(g));
    si.push_back(s_i);
    y.push_back(gdem::evaluate_law(c.law, c.truth, i) + c.sigma * nd(g));
    sy.push_back(c.sigma);
  }
  const auto plain = gdem::fit_power_law<double>(c.law, i_obs, y, sy);
  const auto ev = gdem::fit_power_law<double>(c.law, i_obs, y, sy, si);
  MESSAGE("chi2/dof ignoring I errors " << plain.reduced_chi2 << ", with them " << ev.reduced_chi2);
  CHECK(ev.converged);
  CHECK(plain.reduced_chi2 > 2.0); // the I errors dominate and are not in the weights
  CHECK(ev.reduced_chi2 < 2.0);
  const auto v = as_array(ev.value), e = as_array(ev.std_error), t = as_array(c.truth);
  for (int k = 0; k < 3; ++k)
    CHECK(std::abs(v[k] - t[k]) < 3.0 * e[k]);
}

TEST_CASE("invalid fit input is rejected") {
  const std::vector<double> i{0.01, 0.1, 0.0}, y{0.4, 0.5, 0.6};
  CHECK_THROWS_AS(gdem::fit_power_law(rheology_law::mu1, i, y), gdem::parameter_error);
  const std::vector<double> i2{0.01, 0.1}, y2{0.4, 0.5};
  CHECK_THROWS_AS(gdem::fit_power_law(rheology_law::mu1, i2, y2), gdem::parameter_error);
}

TEST_CASE("Table 1 lookup and the worked example of docs/theory.md §7") {
  CHECK(gdem::srivastava2020_table1.size() == 14);
  const auto row = gdem::srivastava2020_table1_lookup(0.3);
  REQUIRE(row.has_value());
  CHECK(row->a1 == 0.573);
  CHECK(row->a2 == 0.398);
  CHECK(row->a3 == 0.151);
  CHECK(row->a4 == 0.230);
  CHECK(row->amplitude(rheology_law::phi) == 0.230);
  const auto frictionless = gdem::srivastava2020_table1_lookup(0.0);
  REQUIRE(frictionless.has_value());
  CHECK(frictionless->a1 == 0.530);
  CHECK(frictionless->a3 == 0.098);
  CHECK_FALSE(gdem::srivastava2020_table1_lookup(0.2).has_value());
  for (std::size_t k = 1; k < gdem::srivastava2020_table1.size(); ++k)
    CHECK(gdem::srivastava2020_table1[k].mu_s > gdem::srivastava2020_table1[k - 1].mu_s);
  // mu_s = 0.3, tau/p = 0.5: I = ((0.5 - 0.33)/0.573)^(1/0.7) = 0.18, phi = 0.543
  const double inertial = std::pow((0.5 - 0.33) / row->a1, 1.0 / 0.7);
  CHECK(inertial == doctest::Approx(0.18).epsilon(0.01));
  CHECK(gdem::evaluate_law<double>(rheology_law::mu1, {0.33, row->a1, 0.7}, inertial) ==
        doctest::Approx(0.5));
  CHECK(gdem::evaluate_law<double>(rheology_law::phi, {0.59, row->a4, 0.92}, inertial) ==
        doctest::Approx(0.543).epsilon(1e-3));
}

TEST_CASE("float instantiation") {
  std::vector<float> i, y;
  for (float x = 0.01f; x < 0.5f; x *= 1.5f) {
    i.push_back(x);
    y.push_back(0.3f + 0.5f * std::pow(x, 0.6f));
  }
  const auto r = gdem::fit_power_law(rheology_law::mu1, i, y);
  CHECK(r.value.exponent == doctest::Approx(0.6).epsilon(1e-2));
}
