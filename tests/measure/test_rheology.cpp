// Rheology observables from (sigma, L) (docs/theory.md §5): closed forms for simple shear,
// invariance under flow reversal and rotation, arrested flow.
#include <gdem/measure/rheology.hpp>

#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>

using gdem::mat3;
using gdem::vec3;

namespace {
// A compressive-positive stress of a sheared granular state (paper's frame): normal stresses of
// different sizes, shear stress -0.4 (tau_ext = 0.4 drives L_xy > 0), small spurious xz, yz.
mat3<double> sheared_stress() {
  mat3<double> s;
  s << 1.10, -0.40, 0.013, //
      -0.40, 0.95, -0.021, //
      0.013, -0.021, 1.02;
  return s;
}

mat3<double> simple_shear(double g) {
  mat3<double> l = mat3<double>::Zero();
  l(0, 1) = g;
  return l;
}

mat3<double> rotation(const vec3<double>& axis, double angle) {
  return Eigen::AngleAxis<double>(angle, axis.normalized()).toRotationMatrix();
}
} // namespace

TEST_CASE("simple shear along x, gradient y: closed forms of tau, mu_1, mu_2, mu_3, N1, N0") {
  const mat3<double> s = sheared_stress();
  const double g = 0.3;
  const auto r = gdem::compute_rheology(s, simple_shear(g));
  const double p = s.trace() / 3.0;
  CHECK(r.flowing);
  CHECK(r.dissipative);
  CHECK(r.pressure == doctest::Approx(p).epsilon(1e-14));
  CHECK(r.shear_rate == doctest::Approx(g / 2).epsilon(1e-14)); // |D| = |g|/2
  CHECK(r.shear_stress == doctest::Approx(-s(0, 1)).epsilon(1e-13));
  CHECK(r.shear_stress > 0.0);
  CHECK(r.mu1 == doctest::Approx(-s(0, 1) / p).epsilon(1e-13));
  CHECK(r.mu2 == doctest::Approx((s(0, 0) + s(1, 1) - 2 * s(2, 2)) / (2 * p)).epsilon(1e-12));
  CHECK(r.mu3 == doctest::Approx((s(1, 1) - s(0, 0)) / (4 * p)).epsilon(1e-12));
  const double tau = -s(0, 1);
  CHECK(r.n1_over_tau == doctest::Approx((s(1, 1) - s(0, 0)) / tau).epsilon(1e-12));
  CHECK(r.n0_over_tau ==
        doctest::Approx((2 * s(2, 2) - s(0, 0) - s(1, 1)) / (2 * tau)).epsilon(1e-12));
  // planar (d2 = 0, d3 = -d1) and simple shear (|beta| = 1)
  CHECK(r.d_axes.values(0) == doctest::Approx(g / 2).epsilon(1e-13));
  CHECK(std::abs(r.planarity_d2) < 1e-13);
  CHECK(r.planarity_d3 == doctest::Approx(-1.0).epsilon(1e-13));
  CHECK(r.vorticity_parameter == doctest::Approx(1.0).epsilon(1e-13));
  // compressive axis d3_hat along (1, -1, 0)/sqrt(2)
  CHECK(std::abs(r.d_axes.axes.col(2).dot(vec3<double>(1, -1, 0).normalized())) ==
        doctest::Approx(1.0).epsilon(1e-13));
  // I = gamma_dot a / sqrt(p / rho), paper's (half of the dv_x/dy-based) definition
  const double rho = 6.0 / std::numbers::pi;
  CHECK(r.inertial_number == doctest::Approx((g / 2) / std::sqrt(p / rho)).epsilon(1e-13));
  // the stress-based ratios agree with the rate-based ones in this frame
  CHECK(r.stress_shear_ratio == doctest::Approx(r.mu1).epsilon(1e-13));
  CHECK(r.stress_n1_ratio == doctest::Approx(4 * r.mu3).epsilon(1e-12));
  CHECK(r.stress_n0_ratio == doctest::Approx(-r.mu2).epsilon(1e-12));
}

TEST_CASE("tau = -sigma_xy > 0 for sigma = p I - tau_ext (e_x e_y + e_y e_x) and L_xy > 0") {
  const double p = 1e-4, tau_ext = 0.5e-4;
  mat3<double> s = p * mat3<double>::Identity();
  s(0, 1) = s(1, 0) = -tau_ext;
  const auto r = gdem::compute_rheology(s, simple_shear(2e-3));
  CHECK(r.shear_stress == doctest::Approx(tau_ext).epsilon(1e-12));
  CHECK(r.mu1 == doctest::Approx(0.5).epsilon(1e-12));
  CHECK(r.dissipative);
  CHECK(r.mu2 == doctest::Approx(0.0).epsilon(1e-12)); // isotropic normal stresses
  CHECK(std::abs(r.mu3) < 1e-12);
}

TEST_CASE("reversing the flow leaves mu_1, mu_2, mu_3 unchanged") {
  const mat3<double> s = sheared_stress();
  const auto fwd = gdem::compute_rheology(s, simple_shear(0.2));
  SUBCASE("reversed flow with its reversed shear stress") {
    mat3<double> s_rev = s;
    s_rev(0, 1) = s_rev(1, 0) = -s(0, 1);
    s_rev(0, 2) = s_rev(2, 0) = -s(0, 2); // the reflection x -> -x that maps L to -L
    const auto rev = gdem::compute_rheology(s_rev, simple_shear(-0.2));
    CHECK(rev.mu1 == doctest::Approx(fwd.mu1).epsilon(1e-13));
    CHECK(rev.mu2 == doctest::Approx(fwd.mu2).epsilon(1e-13));
    CHECK(rev.mu3 == doctest::Approx(fwd.mu3).epsilon(1e-13));
    CHECK(rev.n1_over_tau == doctest::Approx(fwd.n1_over_tau).epsilon(1e-13));
    CHECK(rev.n0_over_tau == doctest::Approx(fwd.n0_over_tau).epsilon(1e-13));
    CHECK(rev.vorticity_parameter == doctest::Approx(1.0).epsilon(1e-13));
    CHECK(rev.dissipative);
  }
  SUBCASE("reversed flow under the same stress: mu_2, mu_3 even in L, mu_1 odd and flagged") {
    const auto rev = gdem::compute_rheology(s, simple_shear(-0.2));
    CHECK(rev.mu2 == doctest::Approx(fwd.mu2).epsilon(1e-13));
    CHECK(rev.mu3 == doctest::Approx(fwd.mu3).epsilon(1e-13));
    CHECK(rev.mu1 == doctest::Approx(-fwd.mu1).epsilon(1e-13));
    CHECK(rev.shear_stress < 0.0);
    CHECK_FALSE(rev.dissipative); // reported, not hidden
    CHECK(rev.flowing);
  }
}

TEST_CASE("rotating sigma and L together leaves every invariant measure unchanged") {
  const mat3<double> s = sheared_stress();
  const mat3<double> l = simple_shear(0.25);
  const auto ref = gdem::compute_rheology(s, l);
  auto check_same = [&](const mat3<double>& q) {
    const auto r = gdem::compute_rheology<double>(q * s * q.transpose(), q * l * q.transpose());
    CHECK(r.shear_rate == doctest::Approx(ref.shear_rate).epsilon(1e-13));
    CHECK(r.pressure == doctest::Approx(ref.pressure).epsilon(1e-13));
    CHECK(r.mu1 == doctest::Approx(ref.mu1).epsilon(1e-12));
    CHECK(r.mu2 == doctest::Approx(ref.mu2).epsilon(1e-12));
    CHECK(r.mu3 == doctest::Approx(ref.mu3).epsilon(1e-12));
    CHECK(r.n1_over_tau == doctest::Approx(ref.n1_over_tau).epsilon(1e-12));
    CHECK(r.n0_over_tau == doctest::Approx(ref.n0_over_tau).epsilon(1e-12));
    CHECK(r.vorticity_parameter == doctest::Approx(1.0).epsilon(1e-12));
    CHECK(std::abs(r.planarity_d2) < 1e-12);
    CHECK(r.inertial_number == doctest::Approx(ref.inertial_number).epsilon(1e-13));
  };
  SUBCASE("about the vorticity axis z") {
    for (double deg : {7.0, 30.0, 45.0, 90.0, 133.0, 180.0, 271.0})
      check_same(rotation(vec3<double>::UnitZ(), deg * std::numbers::pi / 180.0));
  }
  SUBCASE("about arbitrary axes: simple shear in any orientation") {
    std::mt19937_64 gen(5);
    std::normal_distribution<double> nd;
    for (int k = 0; k < 20; ++k)
      check_same(rotation(vec3<double>(nd(gen), nd(gen), nd(gen)), 3.0 * nd(gen)));
  }
  SUBCASE("the frame-bound stress ratios do change (they assume the paper's frame)") {
    const mat3<double> q = rotation(vec3<double>::UnitZ(), std::numbers::pi / 4);
    const auto r = gdem::compute_rheology<double>(q * s * q.transpose(), q * l * q.transpose());
    CHECK(std::abs(r.stress_shear_ratio - ref.stress_shear_ratio) > 0.01);
  }
}

TEST_CASE("non-viscometric flows show in d2/d1 and beta") {
  const mat3<double> s = mat3<double>::Identity();
  SUBCASE("pure shear: planar, irrotational") {
    mat3<double> l = mat3<double>::Zero();
    l(0, 0) = 0.1;
    l(1, 1) = -0.1;
    const auto r = gdem::compute_rheology(s, l);
    CHECK(std::abs(r.planarity_d2) < 1e-14);
    CHECK(r.planarity_d3 == doctest::Approx(-1.0));
    CHECK(r.vorticity_parameter < 1e-14);
  }
  SUBCASE("axisymmetric extension: d2/d1 = d3/d1 = -1/2") {
    mat3<double> l = mat3<double>::Zero();
    l(0, 0) = 0.2;
    l(1, 1) = l(2, 2) = -0.1;
    const auto r = gdem::compute_rheology(s, l);
    CHECK(r.planarity_d2 == doctest::Approx(-0.5).epsilon(1e-13));
    CHECK(r.planarity_d3 == doctest::Approx(-0.5).epsilon(1e-13));
  }
  SUBCASE("simple shear plus half as much extra rotation: |beta| = 2") {
    mat3<double> l = simple_shear(0.2);
    l(0, 1) += 0.1;
    l(1, 0) -= 0.1;
    const auto r = gdem::compute_rheology(s, l);
    CHECK(r.vorticity_parameter == doctest::Approx(2.0).epsilon(1e-13));
  }
}

TEST_CASE("arrested flow: flowing = false, NaN rate ratios, stress-based ratios") {
  const mat3<double> s = sheared_stress();
  const double p = s.trace() / 3.0;
  for (const double g : {0.0, 1e-12}) {
    CAPTURE(g);
    const auto r = gdem::compute_rheology(s, simple_shear(g));
    CHECK_FALSE(r.flowing);
    CHECK(std::isnan(r.mu1));
    CHECK(std::isnan(r.mu2));
    CHECK(std::isnan(r.mu3));
    CHECK(std::isnan(r.n1_over_tau));
    CHECK(std::isnan(r.vorticity_parameter));
    CHECK(r.stress_shear_ratio == doctest::Approx(0.40 / p).epsilon(1e-13));
    CHECK(r.stress_n1_ratio == doctest::Approx((0.95 - 1.10) / p).epsilon(1e-13));
    CHECK(r.stress_n0_ratio == doctest::Approx((2 * 1.02 - 1.10 - 0.95) / (2 * p)).epsilon(1e-12));
  }
  gdem::rheology_options<double> opt;
  opt.min_shear_rate = 0.2;
  CHECK_FALSE(gdem::compute_rheology(s, simple_shear(0.3), opt).flowing); // |D| = 0.15 < 0.2
  CHECK(gdem::compute_rheology(s, simple_shear(0.5), opt).flowing);
}

TEST_CASE("invalid input is rejected with the parameter named") {
  mat3<double> l = simple_shear(0.1);
  CHECK_THROWS_AS(gdem::compute_rheology<double>(-mat3<double>::Identity(), l),
                  gdem::parameter_error);
  mat3<double> bad = mat3<double>::Identity();
  bad(0, 0) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(gdem::compute_rheology<double>(bad, l), gdem::parameter_error);
}

TEST_CASE("float instantiation") {
  mat3<float> s = mat3<float>::Identity();
  s(0, 1) = s(1, 0) = -0.3f;
  mat3<float> l = mat3<float>::Zero();
  l(0, 1) = 0.1f;
  const auto r = gdem::compute_rheology(s, l);
  CHECK(r.mu1 == doctest::Approx(0.3).epsilon(1e-5));
}
