// The production step on many-particle systems (THEORY.md sections 3-4): NVE conservation in an
// elastic dense packing, flips that change nothing physical, particle reordering.
#include "support.hpp"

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

/// A jammed elastic packing in mechanical equilibrium: random insertion at phi = 0.3, affine
/// compression to phi = 0.68 (above frictionless jamming, ~0.64), then relaxed with the FIRE
/// minimiser (Bitzek et al. 2006) driven by the production step (frictionless Hooke) until every
/// force is below 1e-6 kn a (typical contact forces ~1e-2). Computed once and shared.
const std::pair<gdem::particles<double>, gdem::triclinic_cell<double>>& jammed_packing() {
  static const auto packing = [] {
    dense_options o;
    o.n = 200;
    o.phi = 0.68;
    o.v = 0.0;
    o.seed = 18;
    auto [p, cell] = dense_packing(o);
    const auto cal = gdem::calibrate_hooke<double>(0.0, 1.0, 1.0, 0.0);
    // A minimiser may take longer steps than the dynamics: 4 x 0.02 tc (dt omega_max = 0.3).
    gdem::simulation relax(p, cell, gdem::frictionless<double>({1.0, 0.0}),
                           gdem::fixed_cell<double>{}, gdem::verlet_list<double>(0.3),
                           4.0 * cal.dt);
    double alpha = 0.1, fmax = 1.0;
    int uphill_free = 0;
    for (int k = 0; k < 30000 && fmax > 1e-6; ++k) {
      relax.step();
      auto& s = relax.state();
      double power = 0, v2 = 0, f2 = 0;
      fmax = 0;
      for (std::size_t i = 0; i < s.size(); ++i) {
        power += s.f[i].dot(s.v[i]);
        v2 += s.v[i].squaredNorm();
        f2 += s.f[i].squaredNorm();
        fmax = std::max(fmax, s.f[i].norm());
      }
      if (power <= 0) { // going uphill: stop
        for (auto& v : s.v)
          v.setZero();
        alpha = 0.1;
        uphill_free = 0;
      } else { // steer the velocity towards the force
        const double ratio = std::sqrt(v2 / f2);
        for (std::size_t i = 0; i < s.size(); ++i)
          s.v[i] = (1 - alpha) * s.v[i] + alpha * ratio * s.f[i];
        if (++uphill_free > 5)
          alpha *= 0.99;
      }
    }
    REQUIRE(fmax <= 1e-6);
    return std::pair{relax.state(), cell};
  }();
  return packing;
}

template <class Law>
Law elastic_law();
template <>
gdem::frictionless<double> elastic_law() {
  return gdem::frictionless<double>({1.0, 0.0});
}
template <>
gdem::hooke<double> elastic_law() {
  return gdem::hooke<double>(
      gdem::to_hooke_params(gdem::calibrate_hooke<double>(0.0, 1.0, 1.0, 0.0, 1.0, 0.0)));
}
template <>
gdem::hertz_mindlin<double> elastic_law() {
  gdem::hertz_mindlin<double>::params p; // kn = kt = 1, no damping, mu_s = 0
  return gdem::hertz_mindlin<double>(p);
}

/// Touching pairs (overlap > 0) by id.
template <class Sim>
std::set<id_pair> touching_pairs(const Sim& sim) {
  std::set<id_pair> out;
  const auto& p = sim.state();
  for (const auto& [i, j] : sim.pairs())
    if (sim.cell().min_image(p.s[i], p.s[j]).norm() < p.radius[i] + p.radius[j])
      out.insert(std::minmax(p.id[i], p.id[j]));
  return out;
}

double momentum_scale(const gdem::particles<double>& p) {
  double s = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    s += p.mass[i] * p.v[i].norm();
  return s;
}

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

TEST_CASE_TEMPLATE("elastic dense packing in NVE: energy drift < 1e-4 over 1e4 steps, momentum "
                   "conserved to round-off",
                   Law, gdem::hooke<double>, gdem::hertz_mindlin<double>) {
  // No damping, no friction, dt = 0.02 tc (THEORY.md section 1). Random velocities (and spins)
  // of scale 0.005 sqrt(kn a^2/m) on the jammed packing (Hooke: initial kinetic energy 1/8 of
  // the total); contacts still open and close. Drift: the change of the energy averaged over the
  // first and the last tenth of the run, relative to E0 (the bounded O(dt^2) oscillation of
  // velocity Verlet averages out; its amplitude is checked separately).
  auto p = jammed_packing().first;
  const auto& cell = jammed_packing().second;
  std::mt19937_64 g(123);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.v[i] = 0.005 * vec3(gauss(g), gauss(g), gauss(g));
    p.w[i] = 0.01 * vec3(gauss(g), gauss(g), gauss(g));
  }
  const double dt = gdem::calibrate_hooke<double>(0.0).dt;
  gdem::simulation sim(p, cell, elastic_law<Law>(), gdem::fixed_cell<double>{},
                       gdem::verlet_list<double>(0.3), dt);
  const double e0 = sim.energy(), k0 = sim.translational_energy() + sim.rotational_energy();
  const double kt0 = sim.translational_energy();
  const auto contacts0 = touching_pairs(sim);
  const vec3 p0 = sim.momentum();
  const double pscale = momentum_scale(sim.state());
  // The paper's law runs the 1e4 steps; Hertz–Mindlin, an extra check, runs 2500 (to keep
  // the sanitizer build fast) against the same bound.
  const int steps = std::same_as<Law, gdem::hooke<double>> ? 10000 : 2500;
  const int window = steps / 10, sample = 5; // energy every 5 steps
  double max_dev = 0, e_first = 0, e_last = 0, kt_last = 0, dp = 0;
  for (int k = 1; k <= steps; ++k) {
    sim.step();
    if (k % sample != 0)
      continue;
    const double e = sim.energy();
    max_dev = std::max(max_dev, std::abs(e / e0 - 1.0));
    if (k <= window)
      e_first += e * sample / window;
    if (k > steps - window) {
      e_last += e * sample / window;
      kt_last += sim.translational_energy() * sample / window;
    }
    dp = std::max(dp, (sim.momentum() - p0).norm());
  }
  const double drift = std::abs(e_last - e_first) / e0;
  const auto contacts1 = touching_pairs(sim);
  std::size_t changed = 0;
  for (const auto& c : contacts0)
    changed += contacts1.count(c) ? 0 : 1;
  for (const auto& c : contacts1)
    changed += contacts0.count(c) ? 0 : 1;
  INFO(std::string(Law::name), ": E0 = ", e0, " (kinetic ", k0, "), drift ", drift, ", end-to-end ",
       std::abs(sim.energy() / e0 - 1.0), ", max deviation ", max_dev, ", |dP| ", dp,
       " of sum m|v| ", pscale, ", contacts ", sim.contact_count(), " (", changed,
       " opened or closed), <K_trans> at the end / K_trans(0) = ", kt_last / kt0);
  CHECK(sim.contact_count() > 2 * sim.state().size()); // dense: coordination > 4
  CHECK(drift < 1e-4);
  CHECK(max_dev < 1e-3); // bounded fluctuation
  CHECK(dp < 1e-13 * pscale);
  // Not frozen: energy is exchanged between kinetic and elastic (equipartition would halve the
  // kinetic energy of a harmonic solid) and the contact network changes.
  CHECK(std::abs(kt_last / kt0 - 1.0) > 0.2);
  CHECK(changed > 10);
}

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
  // away (dense flow is chaotic: THEORY.md section 3).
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

namespace {
/// Pairs of the list that are apart (by a margin above round-off) but keep a spring.
template <class Sim>
std::size_t springs_of_pairs_apart(const Sim& sim, std::set<id_pair>& with_spring,
                                   std::size_t& opened) {
  const auto& p = sim.state();
  const auto& pairs = sim.pairs();
  const auto& h = sim.history().values();
  REQUIRE(h.size() == pairs.size());
  std::size_t bad = 0;
  std::set<id_pair> now;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const auto i = pairs[k].i, j = pairs[k].j;
    const double d = sim.cell().min_image(p.s[i], p.s[j]).norm();
    const double rsum = p.radius[i] + p.radius[j];
    const id_pair ids = std::minmax(p.id[i], p.id[j]);
    if (d > rsum * (1 + 1e-12)) {
      bad += h[k] != vec3::Zero() ? 1 : 0;
      opened += with_spring.count(ids);
    } else if (h[k] != vec3::Zero()) {
      now.insert(ids);
    }
  }
  with_spring.swap(now);
  return bad;
}
} // namespace

TEST_CASE_TEMPLATE("a spring resets when its contact opens: through refilterings, rebuilds, "
                   "sorts and threads",
                   S, gdem::nested_verlet_list<double>, gdem::verlet_list<double>) {
  // The force loop zeroes a spring only when its pair was touching at its last evaluation and
  // is apart now (simulation::touched_); every path that changes the list or the histories must
  // keep that record right. After every step, no listed pair that is apart may keep a spring,
  // while many contacts open (and others close) in a sheared dense packing.
  auto [p, c] = dense_packing({.n = 1500, .phi = 0.6, .seed = 5, .v = 0.03, .w = 0.03});
  const auto cal = gdem::calibrate_hooke<double>(0.3);
  for (const unsigned threads : {1u, 2u}) {
    CAPTURE(threads);
    gdem::step_options<double> o;
    o.dt = cal.dt;
    o.threads = threads;
    o.sort_every = 2;
    S nb = [] {
      if constexpr (std::same_as<S, gdem::nested_verlet_list<double>>)
        return S(0.2, 0.02);
      else
        return S(0.2);
    }();
    gdem::simulation sim(p, c, gdem::hooke<double>(gdem::to_hooke_params(cal)),
                         gdem::constant_volume<double>(0.05), nb, o);
    std::set<id_pair> with_spring;
    std::size_t opened = 0, bad = 0;
    const std::size_t builds0 = sim.neighbour().rebuild_count();
    for (int k = 0; k < 300; ++k) {
      sim.step();
      bad += springs_of_pairs_apart(sim, with_spring, opened);
    }
    CHECK(bad == 0);
    CHECK(opened > 100);                                   // contacts did open
    CHECK(with_spring.size() > 500);                       // and springs are kept
    CHECK(sim.neighbour().rebuild_count() - builds0 >= 2); // with list rebuilds and sorts
  }
}
