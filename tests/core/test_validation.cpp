// Bad input raises gdem::parameter_error whose message names the parameter: contact
// parameters, masses, the initial volume fraction, the time step against the fastest contact mode
// (docs/theory.md §1), the neighbour cutoff against the cell width (docs/theory.md §3).
#include "support/support.hpp"
#include "support/type_lists.hpp"

#include <gdem/contact/frictionless.hpp>
#include <gdem/contact/hertz_mindlin.hpp>
#include <gdem/contact/hooke.hpp>
#include <gdem/neighbour/linked_cells.hpp>
#include <gdem/neighbour/verlet_list.hpp>

#include <doctest/doctest.h>

#include <functional>
#include <string>

using namespace gdem_test;

namespace {

/// `f` must throw gdem::parameter_error for `name`, with the name (and `detail`, if given) in
/// the message.
void check_rejects(const std::function<void()>& f, const std::string& name,
                   const std::string& detail = "") {
  INFO("expected a parameter_error for ", name);
  bool thrown = false;
  try {
    f();
  } catch (const gdem::parameter_error& e) {
    thrown = true;
    const std::string what = e.what();
    INFO("message: ", what);
    CHECK(e.parameter() == name);
    CHECK(what.find(name) != std::string::npos);
    if (!detail.empty())
      CHECK(what.find(detail) != std::string::npos);
  }
  CHECK(thrown);
}

gdem::particles<double> pair_of_spheres(double d1 = 1.0, double d2 = 1.0) {
  gdem::particles<double> p;
  p.add(vec3(0.3, 0.5, 0.5), d1, density);
  p.add(vec3(0.7, 0.5, 0.5), d2, density);
  return p;
}

template <class Law>
auto make_sim(const gdem::particles<double>& p, const gdem::triclinic_cell<double>& c,
              const Law& law, double dt) {
  return gdem::simulation(p, c, law, gdem::fixed_cell<double>{}, gdem::all_pairs<double>{}, dt);
}

} // namespace

TEST_CASE("non-positive stiffness is rejected") {
  for (double k : {0.0, -1.0}) {
    gdem::hooke<double>::params hp;
    hp.kn = k;
    check_rejects([&] { gdem::hooke<double>{hp}; }, "contact.kn", "stiffness");
    gdem::hertz_mindlin<double>::params mp;
    mp.kn = k;
    check_rejects([&] { gdem::hertz_mindlin<double>{mp}; }, "contact.kn", "stiffness");
    check_rejects([&] { gdem::frictionless<double>({k, 0.0}); }, "contact.kn", "stiffness");
    check_rejects([&] { gdem::calibrate_hooke<double>(0.3, k); }, "contact.kn");
  }
  gdem::hooke<double>::params hp;
  hp.kt = -0.5;
  check_rejects([&] { gdem::hooke<double>{hp}; }, "contact.kt", "stiffness");
  gdem::hertz_mindlin<double>::params mp;
  mp.kt = -0.5;
  check_rejects([&] { gdem::hertz_mindlin<double>{mp}; }, "contact.kt", "stiffness");
  hp = {};
  hp.gamma_n = -0.1;
  check_rejects([&] { gdem::hooke<double>{hp}; }, "contact.gamma_n");
  hp = {};
  hp.gamma_t = -0.1;
  check_rejects([&] { gdem::hooke<double>{hp}; }, "contact.gamma_t");
  // kt = 0 (no tangential spring) is legal.
  hp = {};
  hp.kt = 0.0;
  CHECK_NOTHROW(gdem::hooke<double>{hp});
}

TEST_CASE("non-positive mass, density or diameter is rejected") {
  gdem::particles<double> p;
  for (double m : {0.0, -2.0}) {
    check_rejects([&] { p.add_with_mass(vec3(0.5, 0.5, 0.5), 1.0, m); }, "particle.mass");
    check_rejects([&] { p.add(vec3(0.5, 0.5, 0.5), 1.0, m); }, "particle.density");
    check_rejects([&] { p.add(vec3(0.5, 0.5, 0.5), m, density); }, "particle.diameter");
    check_rejects([&] { gdem::calibrate_hooke<double>(0.3, 1.0, m); }, "particle.mass");
  }
  CHECK(p.size() == 0); // nothing half-added
  // A mass corrupted after construction of the particle set is caught by the simulation.
  auto bad = pair_of_spheres();
  bad.mass[1] = 0.0;
  const gdem::triclinic_cell<double> cell(10, 10, 10);
  check_rejects([&] { make_sim(bad, cell, gdem::hooke<double>{}, 0.01); }, "particle.mass");
  bad.mass[1] = -1.0;
  check_rejects([&] { make_sim(bad, cell, gdem::frictionless<double>{}, 0.01); }, "particle.mass");
}

TEST_CASE("negative friction coefficient is rejected") {
  gdem::hooke<double>::params hp;
  hp.mu_s = -0.01;
  check_rejects([&] { gdem::hooke<double>{hp}; }, "contact.friction", "mu_s");
  gdem::hertz_mindlin<double>::params mp;
  mp.mu_s = -0.3;
  check_rejects([&] { gdem::hertz_mindlin<double>{mp}; }, "contact.friction", "mu_s");
  check_rejects([&] { gdem::calibrate_hooke<double>(-0.1); }, "contact.friction", "mu_s");
  hp.mu_s = 0.0; // frictionless limit of the history law is legal
  CHECK_NOTHROW(gdem::hooke<double>{hp});
}

TEST_CASE("a volume fraction too high to insert is rejected") {
  gdem::packing_options<double> o;
  o.particles = 300;
  for (double phi : {0.5, 0.74, 1.2, 0.0, -0.1}) {
    o.volume_fraction = phi;
    check_rejects([&] { gdem::random_packing<double>(o); }, "system.initial_volume_fraction");
  }
  // Within the accepted range but out of reach for the insertion budget: the same error, raised
  // by the insertion itself.
  o.volume_fraction = 0.3;
  o.max_attempts_per_particle = 2;
  check_rejects([&] { gdem::random_packing<double>(o); }, "system.initial_volume_fraction",
                "too high to insert");
}

TEST_CASE("random packing: non-overlapping, polydisperse, at the requested phi, reproducible") {
  gdem::packing_options<double> o;
  o.particles = 300;
  o.volume_fraction = 0.05; // the paper's initial state
  o.seed = 77;
  const auto [p, cell] = gdem::random_packing<double>(o);
  REQUIRE(p.size() == 300);
  CHECK(p.total_solid_volume() / cell.volume() == doctest::Approx(0.05).epsilon(1e-12));
  double dmin = 10, dmax = 0, mean = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double d = 2 * p.radius[i];
    dmin = std::min(dmin, d);
    dmax = std::max(dmax, d);
    mean += d / static_cast<double>(p.size());
    CHECK(p.mass[i] == doctest::Approx(density * std::numbers::pi * d * d * d / 6).epsilon(1e-14));
    CHECK(p.inertia[i] == doctest::Approx(p.mass[i] * d * d / 10).epsilon(1e-14));
    CHECK(p.v[i].norm() == 0.0);
  }
  CHECK(dmin >= 0.9);
  CHECK(dmax <= 1.1);
  CHECK(dmax - dmin > 0.15);                         // spread over the range
  CHECK(mean == doctest::Approx(1.0).epsilon(0.02)); // uniform: mean 1 +- 0.2/sqrt(12 N)
  std::size_t overlaps = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j)
      overlaps += cell.min_image(p.s[i], p.s[j]).norm() < p.radius[i] + p.radius[j] ? 1 : 0;
  CHECK(overlaps == 0);
  const auto [q, cell_q] = gdem::random_packing<double>(o);
  CHECK(q.s == p.s);
  CHECK(q.radius == p.radius);
  o.seed = 78;
  const auto [r, cell_r] = gdem::random_packing<double>(o);
  CHECK(r.s != p.s);
}

TEST_CASE("a time step too large for the fastest contact mode is rejected") {
  // Fastest mode of the lightest pair (two spheres of the smallest diameter, me = m_min / 2):
  // normal sqrt(kn/me); with rotation the tangential mode sqrt(7/2 kt/me) (docs/theory.md §1).
  // The step is rejected above dt omega_max = 0.5.
  const auto cal = gdem::calibrate_hooke<double>(0.3);
  const gdem::hooke<double> law(gdem::to_hooke_params(cal));
  const auto p = pair_of_spheres(0.9, 1.1);
  const gdem::triclinic_cell<double> cell(10, 10, 10);
  const double me_min = 0.5 * density * std::numbers::pi * 0.9 * 0.9 * 0.9 / 6;
  const double omega_n = std::sqrt(cal.kn / me_min), omega_t = std::sqrt(3.5 * cal.kt / me_min);
  const double limit = 0.5 / omega_t;
  CHECK_NOTHROW(make_sim(p, cell, law, cal.dt)); // the paper's dt = 0.02 tc
  CHECK_NOTHROW(make_sim(p, cell, law, 0.999 * limit));
  check_rejects([&] { make_sim(p, cell, law, 1.001 * limit); }, "run.dt", "fastest contact mode");
  // Between the tangential and the normal limits: too large with rotation (Hooke), fine for
  // the frictionless law, which has no tangential mode.
  const double between = 0.5 * (0.5 / omega_t + 0.5 / omega_n);
  check_rejects([&] { make_sim(p, cell, law, between); }, "run.dt", "fastest contact mode");
  CHECK_NOTHROW(make_sim(p, cell, gdem::frictionless<double>({cal.kn, cal.gamma_n}), between));
  check_rejects([&] { make_sim(p, cell, gdem::frictionless<double>{}, 0.501 / omega_n); },
                "run.dt");
  // Hertz: stiffer with overlap; its limit uses a design overlap, and a huge step is rejected.
  check_rejects([&] { make_sim(p, cell, gdem::hertz_mindlin<double>{}, 5.0); }, "run.dt");
  for (double dt : {0.0, -0.01})
    check_rejects([&] { make_sim(p, cell, law, dt); }, "run.dt");
}

TEST_CASE_TEMPLATE_DEFINE("a cutoff larger than half the smallest cell width is rejected", S,
                          cutoff_rejected) {
  // Two spheres of diameters 1.1 and 0.9: contact cutoff 2 R_max = 1.1 (+ skin for a Verlet list).
  const auto p = pair_of_spheres(1.1, 0.9);
  const double reach = 1.1 + S{}.skin();
  auto make = [&](const mat3& h) {
    return gdem::simulation(p, gdem::triclinic_cell<double>(h), gdem::frictionless<double>{},
                            gdem::fixed_cell<double>{}, S{}, 0.01);
  };
  mat3 h = mat3::Zero();
  h.diagonal() << 6.0, 6.0, 2.0 * reach * 1.01;
  CHECK_NOTHROW(make(h));
  h(2, 2) = 2.0 * reach * 0.99;
  check_rejects([&] { make(h); }, "neighbour.cutoff", "half the smallest cell width");
  // Tilting narrows the cell: the perpendicular width, not the box length, is what counts.
  h.diagonal() << 2.0 * reach * 1.05, 6.0, 6.0;
  h(0, 1) = 0.0;
  CHECK_NOTHROW(make(h));
  h(0, 1) = 0.5 * 6.0; // width along x: Lx / sqrt(1 + (xy/Ly)^2) = 0.894 Lx
  check_rejects([&] { make(h); }, "neighbour.cutoff");
}
TEST_CASE_TEMPLATE_APPLY(cutoff_rejected, gdem_test::all_strategies);

TEST_CASE("other invalid settings name their parameter") {
  check_rejects([] { gdem::verlet_list<double>(-0.1); }, "neighbour.skin");
  const auto p = pair_of_spheres();
  const gdem::triclinic_cell<double> cell(10, 10, 10);
  for (double threshold : {0.4, 1.0}) {
    check_rejects(
        [&] {
          gdem::simulation(p, cell, gdem::hooke<double>{}, gdem::fixed_cell<double>{},
                           gdem::all_pairs<double>{},
                           gdem::step_options<double>{.dt = 0.01, .flip_threshold = threshold});
        },
        "run.flip_threshold");
  }
  auto sim = make_sim(p, cell, gdem::hooke<double>{}, 0.01);
  check_rejects([&] { sim.reorder({0}); }, "reorder.order");
  check_rejects([&] { sim.reorder({1, 1}); }, "reorder.order");
  check_rejects([&] { sim.reorder({0, 2}); }, "reorder.order");
  CHECK_NOTHROW(sim.reorder({1, 0}));
  CHECK(sim.state().id[0] == 1);
  // particles::permute checks before anything moves: a rejected order leaves the particles.
  auto q = pair_of_spheres();
  const auto before = q.s;
  for (const std::vector<std::size_t>& bad :
       {std::vector<std::size_t>{1, 1}, std::vector<std::size_t>{0, 2},
        std::vector<std::size_t>{0}})
    check_rejects([&] { q.permute(bad); }, "particles.permute.order");
  CHECK(q.s == before);
  q.permute({1, 0});
  CHECK(q.s[0] == before[1]);
  CHECK(q.id[0] == 1);
}
