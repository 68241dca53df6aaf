// Contacts, rattlers, Z2, fabric tensor and theta_c (docs/theory.md §5).
#include <gdem/measure/contacts.hpp>
#include <gdem/measure/fabric.hpp>

#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>
#include <set>
#include <utility>
#include <vector>

using gdem::contact_record;
using gdem::mat3;
using gdem::vec3;

namespace {
using rec = contact_record<double>;
const vec3<double> ez = vec3<double>::UnitZ();

rec touch(std::uint32_t i, std::uint32_t j, double fn, vec3<double> n = ez) {
  return {i, j, n, fn};
}

vec3<double> random_unit(std::mt19937_64& g) {
  std::normal_distribution<double> nd;
  return vec3<double>(nd(g), nd(g), nd(g)).normalized();
}

// Independent reference: rattlers by repeated removal over adjacency sets.
std::set<std::uint32_t> reference_rattlers(const std::vector<rec>& c, std::uint32_t n,
                                           bool iterate) {
  std::set<std::uint32_t> rattlers;
  for (;;) {
    std::vector<int> deg(n, 0);
    for (const auto& k : c)
      if (k.normal_force > 0 && !rattlers.count(k.i) && !rattlers.count(k.j)) {
        deg[k.i]++;
        deg[k.j]++;
      }
    std::set<std::uint32_t> next = rattlers;
    for (std::uint32_t p = 0; p < n; ++p)
      if (deg[p] < 2)
        next.insert(p);
    const bool changed = next != rattlers;
    rattlers = next;
    if (!iterate || !changed)
      break;
  }
  return rattlers;
}
} // namespace

TEST_CASE("hand-built network: force-bearing contacts, rattlers, Nc, Z, Z2") {
  // triangle 0-1-2 loaded; 3 hangs on 0 by one contact; 4 touches 1 in tension (F_n < 0) and 2
  // with F_n = 0 exactly; 5 touches nothing.
  const std::vector<rec> c{touch(0, 1, 1.0), touch(1, 2, 0.5),  touch(2, 0, 2.0),
                           touch(3, 0, 0.1), touch(4, 1, -0.2), touch(4, 2, 0.0)};
  std::vector<std::uint8_t> rattler;
  std::vector<std::uint32_t> degree;
  const auto k = gdem::count_contacts(c, 6, rattler, degree);
  CHECK(k.n_records == 6);
  CHECK(k.n_force_bearing == 4);
  CHECK(k.n_rattlers == 3);
  CHECK(k.n_network == 3);
  CHECK(k.passes == 1);
  CHECK(rattler == std::vector<std::uint8_t>{0, 0, 0, 1, 1, 1});
  CHECK(degree == std::vector<std::uint32_t>{3, 2, 2, 1, 0, 0});
  CHECK(k.coordination == doctest::Approx(2.0 * 4 / 6));
  CHECK(k.coordination_nonrattler == doctest::Approx(2.0 * 3 / 3));
}

TEST_CASE("single-pass (paper) and iterative rattler removal differ on a dangling chain") {
  // square 0-1-2-3 (each degree 2) plus a chain 3-4-5-6 hanging off it, and a loaded pair 7-8.
  const std::vector<rec> c{touch(0, 1, 1), touch(1, 2, 1), touch(2, 3, 1), touch(3, 0, 1),
                           touch(3, 4, 1), touch(4, 5, 1), touch(5, 6, 1), touch(7, 8, 1)};
  SUBCASE("single pass: only the chain end and the isolated pair are rattlers") {
    const auto k = gdem::count_contacts(c, 9);
    CHECK(k.n_rattlers == 3); // 6, 7, 8
    CHECK(k.n_network == 6);  // square + 3-4 + 4-5
    CHECK(k.coordination_nonrattler == doctest::Approx(12.0 / 6.0));
  }
  SUBCASE("iterative: the chain is peeled back to the square") {
    gdem::contact_options opt;
    opt.removal = gdem::rattler_removal::iterative;
    const auto k = gdem::count_contacts(c, 9, opt);
    CHECK(k.n_rattlers == 5); // 4, 5, 6, 7, 8; nothing of the square
    CHECK(k.n_network == 4);
    CHECK(k.passes == 4); // {6,7,8} -> 5 -> 4 -> no change
    CHECK(k.coordination_nonrattler == doctest::Approx(8.0 / 4.0));
  }
}

TEST_CASE("simple cubic lattice: Z = Z2 = 6, no rattlers") {
  const std::uint32_t m = 5, n = m * m * m;
  auto id = [](std::uint32_t x, std::uint32_t y, std::uint32_t z) {
    return (x % m) + m * ((y % m) + m * (z % m));
  };
  std::vector<rec> c;
  for (std::uint32_t x = 0; x < m; ++x)
    for (std::uint32_t y = 0; y < m; ++y)
      for (std::uint32_t z = 0; z < m; ++z) {
        c.push_back(touch(id(x, y, z), id(x + 1, y, z), 1.0, vec3<double>::UnitX()));
        c.push_back(touch(id(x, y, z), id(x, y + 1, z), 1.0, vec3<double>::UnitY()));
        c.push_back(touch(id(x, y, z), id(x, y, z + 1), 1.0, vec3<double>::UnitZ()));
      }
  const auto ms = gdem::measure_microstructure(c, n, mat3<double>::Identity());
  CHECK(ms.counts.n_rattlers == 0);
  CHECK(ms.counts.coordination == doctest::Approx(6.0));
  CHECK(ms.counts.coordination_nonrattler == doctest::Approx(6.0));
  // cubic symmetry: <nn> = I/3, A = 0
  CHECK(ms.fab.tensor.norm() < 1e-13);
}

TEST_CASE("random networks agree with an independent reference count") {
  std::mt19937_64 g(17);
  for (int trial = 0; trial < 30; ++trial) {
    const std::uint32_t n = 40;
    std::uniform_int_distribution<std::uint32_t> pick(0, n - 1);
    std::uniform_real_distribution<double> force(-0.5, 1.0);
    std::set<std::pair<std::uint32_t, std::uint32_t>> seen;
    std::vector<rec> c;
    for (int e = 0; e < 50; ++e) {
      std::uint32_t i = pick(g), j = pick(g);
      if (i == j || !seen.insert({std::min(i, j), std::max(i, j)}).second)
        continue;
      c.push_back(touch(i, j, force(g), random_unit(g)));
    }
    for (const bool iterate : {false, true}) {
      gdem::contact_options opt;
      opt.removal = iterate ? gdem::rattler_removal::iterative : gdem::rattler_removal::single_pass;
      std::vector<std::uint8_t> mask;
      std::vector<std::uint32_t> degree;
      const auto k = gdem::count_contacts(c, n, mask, degree, opt);
      const auto ref = reference_rattlers(c, n, iterate);
      std::size_t nc = 0, fb = 0;
      for (const auto& x : c) {
        fb += x.normal_force > 0;
        nc += x.normal_force > 0 && !ref.count(x.i) && !ref.count(x.j);
      }
      CHECK(k.n_rattlers == ref.size());
      CHECK(k.n_force_bearing == fb);
      CHECK(k.n_network == nc);
      for (std::uint32_t p = 0; p < n; ++p)
        CHECK(bool(mask[p]) == bool(ref.count(p)));
      if (ref.size() < n)
        CHECK(k.coordination_nonrattler ==
              doctest::Approx(2.0 * double(nc) / double(n - ref.size())));
    }
  }
}

TEST_CASE("contact lists are validated") {
  CHECK_THROWS_AS(gdem::count_contacts(std::vector<rec>{touch(0, 3, 1)}, 3), gdem::parameter_error);
  CHECK_THROWS_AS(gdem::count_contacts(std::vector<rec>{touch(1, 1, 1)}, 3), gdem::parameter_error);
  const auto all_rattlers = gdem::count_contacts(std::vector<rec>{touch(0, 1, 1)}, 2);
  CHECK(all_rattlers.n_rattlers == 2);
  CHECK(std::isnan(all_rattlers.coordination_nonrattler));
}

TEST_CASE("fabric: 1e5 isotropic random normals give |A| < 0.05") {
  std::mt19937_64 g(3);
  std::vector<vec3<double>> normals(100000);
  for (auto& n : normals)
    n = random_unit(g);
  const auto f = gdem::fabric_tensor_from_normals(std::span<const vec3<double>>(normals));
  MESSAGE("|A| for 1e5 isotropic normals = " << f.tensor.norm());
  CHECK(f.n_contacts == 100000);
  CHECK(f.tensor.norm() < 0.05);
  CHECK(std::abs(f.tensor.trace()) < 1e-12); // deviatoric
}

TEST_CASE("fabric: all normals along one axis give A = (15/2)(u u - I/3)") {
  std::mt19937_64 g(4);
  for (int t = 0; t < 5; ++t) {
    const vec3<double> u = t == 0 ? ez : random_unit(g);
    std::vector<vec3<double>> normals;
    for (int k = 0; k < 100; ++k)
      normals.push_back(k % 3 == 0 ? vec3<double>(-u) : u); // the sign of n does not matter
    const auto f = gdem::fabric_tensor_from_normals(std::span<const vec3<double>>(normals));
    const mat3<double> expected = 7.5 * (u * u.transpose() - mat3<double>::Identity() / 3.0);
    CHECK((f.tensor - expected).norm() < 1e-13);
    if (t == 0) {
      CHECK(f.tensor(2, 2) == doctest::Approx(5.0));
      CHECK(f.tensor(0, 0) == doctest::Approx(-2.5));
      CHECK(f.na0 == doctest::Approx(7.5));
    }
  }
}

TEST_CASE("fabric normalisation: normals drawn from P(n) = (1 + A0:nn)/(4 pi) return A0") {
  mat3<double> a0;
  a0 << 0.3, -0.25, 0.05, //
      -0.25, -0.1, 0.0,   //
      0.05, 0.0, -0.2;
  const double bound =
      1.0 + Eigen::SelfAdjointEigenSolver<mat3<double>>(a0).eigenvalues().maxCoeff();
  std::mt19937_64 g(8);
  std::uniform_real_distribution<double> u(0.0, bound);
  gdem::fabric_accumulator<double> acc;
  while (acc.count() < 200000) {
    const vec3<double> n = random_unit(g);
    if (u(g) < 1.0 + n.dot(a0 * n))
      acc.add(n);
  }
  const mat3<double> a = acc.tensor();
  MESSAGE("recovered A - A0, max |component| = " << (a - a0).cwiseAbs().maxCoeff());
  CHECK((a - a0).cwiseAbs().maxCoeff() < 0.03);
}

TEST_CASE("fabric uses only network contacts (force-bearing, no rattler ends)") {
  // loaded triangle 0-1-2 with normals along x; a rattler 3 (one contact along z) and a tensile
  // contact along y must not enter A.
  const vec3<double> ex = vec3<double>::UnitX(), ey = vec3<double>::UnitY();
  const std::vector<rec> c{touch(0, 1, 1, ex), touch(1, 2, 1, ex), touch(2, 0, 1, ex),
                           touch(3, 0, 1, ez), touch(1, 2, -1, ey)};
  const auto ms = gdem::measure_microstructure(c, 4, mat3<double>::Identity());
  CHECK(ms.counts.n_network == 3);
  CHECK(ms.fab.n_contacts == 3);
  CHECK((ms.fab.tensor - 7.5 * (ex * ex.transpose() - mat3<double>::Identity() / 3.0)).norm() <
        1e-13);
}

TEST_CASE("theta_c: a rotated fabric against simple-shear D gives the known angle") {
  mat3<double> l = mat3<double>::Zero();
  l(0, 1) = 0.2; // D axes: d1 along (1,1,0), d3 (compressive) along (1,-1,0)
  const mat3<double> d = 0.5 * (l + l.transpose());
  const auto ax = gdem::symmetric_principal_axes(d);
  const vec3<double> d1 = ax.axes.col(0), d3 = ax.axes.col(2);
  CHECK(std::abs(d3.dot(vec3<double>(1, -1, 0).normalized())) == doctest::Approx(1.0));
  const mat3<double> id = mat3<double>::Identity();
  for (const double deg : {0.0, 5.0, 20.0, 45.0, 60.0, 89.0, 90.0, 120.0, 170.0}) {
    CAPTURE(deg);
    const double t = deg * std::numbers::pi / 180.0;
    const vec3<double> a1 = std::cos(t) * d3 + std::sin(t) * d1; // in the flow plane
    const double expected = std::acos(std::abs(std::cos(t)));    // folded into [0, 90 deg]
    // uniaxial fabric along a1 plus a vorticity component that must not matter
    for (const double vort : {0.0, 0.4, 3.0}) {
      CAPTURE(vort);
      const mat3<double> a =
          1.2 * (a1 * a1.transpose() - id / 3.0) + vort * (ez * ez.transpose() - id / 3.0);
      CHECK(gdem::misalignment_angle(a, d) == doctest::Approx(expected).epsilon(1e-10));
      CHECK(gdem::misalignment_angle<double>(a, d1, d3) ==
            doctest::Approx(expected).epsilon(1e-10));
    }
  }
  // the same from an actual contact list whose normals spread about a1 at 25 deg from d3
  const double t = 25.0 * std::numbers::pi / 180.0;
  std::mt19937_64 g(12);
  std::normal_distribution<double> nd(0.0, 0.3);
  std::vector<rec> c;
  const std::uint32_t n = 1000;
  for (std::uint32_t k = 0; k < 2 * n; ++k) {
    const double s = t + nd(g);
    const vec3<double> nrm = (std::cos(s) * d3 + std::sin(s) * d1 + 0.3 * nd(g) * ez).normalized();
    c.push_back(touch(k % n, (k + 1 + k / n) % n, 1.0, nrm));
  }
  const auto ms = gdem::measure_microstructure(c, n, d);
  CHECK(ms.counts.n_rattlers == 0);
  MESSAGE("theta_c of a spread fabric at 25 deg: " << gdem::to_degrees(ms.theta_c));
  CHECK(gdem::to_degrees(ms.theta_c) == doctest::Approx(25.0).epsilon(0.08));
}

TEST_CASE("float instantiation") {
  std::vector<contact_record<float>> c{{0, 1, vec3<float>::UnitX(), 1.f},
                                       {1, 2, vec3<float>::UnitX(), 1.f},
                                       {2, 0, vec3<float>::UnitX(), 1.f}};
  const auto ms = gdem::measure_microstructure(c, 3, mat3<float>::Identity());
  CHECK(ms.counts.coordination_nonrattler == doctest::Approx(2.0));
  CHECK(ms.fab.tensor(0, 0) == doctest::Approx(5.0).epsilon(1e-5));
}
