// The production step on many-particle systems (docs/theory.md §§3-4): the frictionless limit
// of the history law, flips that change nothing physical, particle reordering.
#include "support/support.hpp"

#include <gdem/contact/frictionless.hpp>
#include <gdem/contact/hertz_mindlin.hpp>
#include <gdem/contact/hooke.hpp>
#include <gdem/ensemble/constant_volume.hpp>
#include <gdem/neighbour/nested_verlet_list.hpp>
#include <gdem/neighbour/verlet_list.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <numeric>
#include <random>

using namespace gdem_test;

namespace {
/// Largest distance between the same particles of two simulations of the same lattice (which
/// may be described by different, flipped cells), modulo lattice vectors.
template <class SimA, class SimB>
double max_separation(const SimA& a, const SimB& b) {
  const auto& pa = a.state();
  const auto& pb = b.state();
  const auto slot_b = slots_by_id(pb);
  double worst = 0;
  for (std::size_t i = 0; i < pa.size(); ++i) {
    const vec3 d = a.cell().to_real(pa.s[i]) - b.cell().to_real(pb.s[slot_b[pa.id[i]]]);
    vec3 red = a.cell().to_reduced(d);
    red = red - red.array().round().matrix();
    worst = std::max(worst, a.cell().to_real(red).norm());
  }
  return worst;
}

/// Forces, torques, histories and stress of two simulations of the same system agree, particle
/// by particle (matched by id) and contact by contact (matched by id pair), to `tol` relative to
/// the largest value of each quantity.
template <class SimA, class SimB>
void check_same_physics(const SimA& a, const SimB& b, double tol) {
  const auto& pa = a.state();
  const auto& pb = b.state();
  REQUIRE(pa.size() == pb.size());
  const auto slot_b = slots_by_id(pb);
  double fmax = 0, tmax = 0, df = 0, dtq = 0;
  for (std::size_t i = 0; i < pa.size(); ++i) {
    const std::size_t j = slot_b[pa.id[i]];
    fmax = std::max(fmax, pa.f[i].norm());
    tmax = std::max(tmax, pa.torque[i].norm());
    df = std::max(df, (pa.f[i] - pb.f[j]).norm());
    dtq = std::max(dtq, (pa.torque[i] - pb.torque[j]).norm());
  }
  INFO("max |df| / max |f| = ", df / fmax, ", max |dt| / max |t| = ", dtq / tmax);
  CHECK(fmax > 0.0);
  CHECK(df <= tol * fmax);
  CHECK(dtq <= tol * tmax);
  const auto ha = histories_by_id(a), hb = histories_by_id(b);
  CHECK(ha.size() == hb.size());
  double hmax = 0, dh = 0;
  std::size_t unmatched = 0;
  for (const auto& [key, h] : ha) {
    hmax = std::max(hmax, h.norm());
    const auto it = hb.find(key);
    if (it == hb.end()) {
      ++unmatched;
      continue;
    }
    dh = std::max(dh, (h - it->second).norm());
  }
  INFO("active histories ", ha.size(), ", max |du| / max |u| = ", dh / hmax);
  CHECK(unmatched == 0);
  CHECK(dh <= tol * hmax);
  CHECK((a.stress() - b.stress()).norm() <= tol * a.stress().norm());
  CHECK(a.contact_count() == b.contact_count());
}

} // namespace

TEST_CASE("frictionless Hooke and the history law with mu_s = 0 give the same dynamics") {
  // The NVE test above runs the history law; its frictionless limit must be the no-history law
  // (which the kernel runs without spins or histories).
  auto p = jammed_packing().first;
  const auto& cell = jammed_packing().second;
  std::mt19937_64 g(5);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (std::size_t i = 0; i < p.size(); ++i)
    p.v[i] = 0.01 * vec3(gauss(g), gauss(g), gauss(g));
  const double dt = gdem::calibrate_hooke<double>(0.0).dt;
  gdem::simulation a(p, cell, elastic_law<gdem::frictionless<double>>(), gdem::fixed_cell<double>{},
                     gdem::verlet_list<double>(0.3), dt);
  gdem::simulation b(p, cell, elastic_law<gdem::hooke<double>>(), gdem::fixed_cell<double>{},
                     gdem::verlet_list<double>(0.3), dt);
  for (int k = 0; k < 200; ++k) {
    a.step();
    b.step();
  }
  CHECK(max_separation(a, b) < 1e-13);
  CHECK(b.energy() == doctest::Approx(a.energy()).epsilon(1e-13));
  CHECK(b.rotational_energy() == 0.0);
  CHECK(b.history().active_count() == 0);
  CHECK(a.contact_count() > 2 * p.size());
}

TEST_CASE("a flip inside the production step changes nothing physical") {
  // Sheared frictional dense flow (the paper's Hooke law, dt = 0.02 tc) under a prescribed simple
  // shear L = gamma_dot e_x e_y^T. Run B flips when the tilt passes 0.6 Lx, run A, otherwise
  // identical, only at 0.95 Lx. At B's first flip (A still unflipped) forces, torques,
  // histories (by id pair) and stress agree to 1e-12 relative. Afterwards the runs, whose flips
  // keep happening at different steps, diverge no faster than A and a copy of A started 1 ulp
  // away (dense flow is chaotic: docs/theory.md §3).
  dense_options o;
  o.n = 200;
  o.phi = 0.58;
  o.xy = 0.45;
  o.v = 0.05;
  o.w = 0.02;
  o.seed = 3;
  const auto [p, cell] = dense_packing(o);
  const auto cal = gdem::calibrate_hooke<double>(0.3);
  prescribed_gradient shear;
  shear.l(0, 1) = 0.1;
  using sim_t =
      gdem::simulation<gdem::hooke<double>, prescribed_gradient, gdem::verlet_list<double>>;
  const gdem::hooke<double> law(gdem::to_hooke_params(cal));
  sim_t a(p, cell, law, shear, gdem::verlet_list<double>(0.3),
          gdem::step_options<double>{.dt = cal.dt, .flip_threshold = 0.95});
  sim_t b(p, cell, law, shear, gdem::verlet_list<double>(0.3),
          gdem::step_options<double>{.dt = cal.dt, .flip_threshold = 0.6});
  int warmup = 0;
  while (b.flip_count() == 0 && warmup < 2000) {
    a.step();
    b.step();
    ++warmup;
  }
  REQUIRE(b.flip_count() == 1);
  CHECK(a.flip_count() == 0);
  CHECK(warmup > 20); // histories have developed
  CHECK((a.cell().h() - b.cell().h()).norm() > 0.5 * a.cell().h()(0, 0));
  CHECK((a.cell().deformation_gradient() - b.cell().deformation_gradient()).norm() < 1e-12);
  CHECK(histories_by_id(a).size() > a.state().size() / 2);
  check_same_physics(a, b, 1e-12);
  CHECK(max_separation(a, b) < 1e-12);

  // Divergence afterwards, against two runs with the same flips started 1 ulp apart.
  sim_t c = a;
  c.state().s[0][0] = std::nextafter(c.state().s[0][0], 2.0);
  double worst_ratio = 0, d_ab = 0, d_ac = 0;
  const double floor = 1e-14; // below this both separations are round-off
  const int steps = 1500;
  for (int k = 1; k <= steps; ++k) {
    a.step();
    b.step();
    c.step();
    d_ab = max_separation(a, b);
    d_ac = max_separation(a, c);
    worst_ratio = std::max(worst_ratio, d_ab / std::max(d_ac, floor));
  }
  INFO("after ", steps, " steps: |A-B| = ", d_ab, ", |A-C| = ", d_ac, ", worst ratio ", worst_ratio,
       ", flips A ", a.flip_count(), ", B ", b.flip_count());
  CHECK(a.flip_count() >= 3);
  CHECK(b.flip_count() >= 3);
  CHECK(d_ac > 1e3 * floor); // chaos amplified the 1 ulp
  // The flip re-expresses every coordinate (a few ulp each) where C moved one coordinate by one
  // ulp, so B starts a few times further from A; it must not grow away faster (measured <= 8).
  CHECK(worst_ratio < 30.0);
}

TEST_CASE("reordering particles changes no force and keeps contact histories") {
  // A frictional packing with developed tangential springs; simulation::reorder with a random
  // permutation. Forces, torques, histories and stress must be those of the unreordered state
  // (no history advanced, none lost or reversed); then both runs continue in step.
  dense_options o;
  o.n = 200;
  o.phi = 0.55;
  o.v = 0.03;
  o.w = 0.03;
  o.seed = 9;
  const auto [p, cell] = dense_packing(o);
  const auto cal = gdem::calibrate_hooke<double>(0.3);
  gdem::simulation a(p, cell, gdem::hooke<double>(gdem::to_hooke_params(cal)),
                     gdem::fixed_cell<double>{}, gdem::verlet_list<double>(0.3), cal.dt);
  a.run(100);
  REQUIRE(histories_by_id(a).size() > 100);
  auto b = a;
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), std::mt19937_64(4));
  b.reorder(order);
  for (std::size_t k = 0; k < order.size(); ++k)
    CHECK(b.state().id[k] == a.state().id[order[k]]);
  check_same_physics(a, b, 1e-12);
  CHECK(b.potential_energy() == doctest::Approx(a.potential_energy()).epsilon(1e-12));
  for (int k = 0; k < 20; ++k) {
    a.step();
    b.step();
  }
  check_same_physics(a, b, 1e-10);
  CHECK(max_separation(a, b) < 1e-12);
}
