// Contact laws on binary collisions (docs/theory.md §2): Coulomb friction (cap, sticking,
// sliding), lever arms, Hertz–Mindlin and frictionless basics.
#include "support/collision.hpp"
#include "support/type_lists.hpp"

#include <gdem/contact/frictionless.hpp>
#include <gdem/contact/hertz_mindlin.hpp>
#include <gdem/contact/hooke.hpp>
#include <gdem/measure/collision.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

using namespace gdem_test;
using std::numbers::pi;

// ---- friction
// ------------------------------------------------------------------------------------

TEST_CASE("Coulomb law at one contact: stick, slide and elastic unloading") {
  // Fixed overlap and a constant tangential velocity: the spring loads elastically,
  // f = -(kt u + gamma_t me v_t) with u = sum v_t dt, until it reaches mu_s F_n; it then slides at
  // the cap with u = -(f + gamma_t me v_t)/kt. Reversing v_t unloads elastically from the cap
  // (slope kt v dt per step) down to -mu_s F_n, where it slides the other way.
  gdem::hooke<double>::params prm;
  prm.kn = 1.0;
  prm.kt = 0.8;
  prm.gamma_n = 0.3;
  prm.gamma_t = 0.1;
  prm.mu_s = 0.3;
  const gdem::hooke<double> law(prm);
  gdem::contact_geometry<double> g{};
  g.n = vec3(0, 0, 1);
  g.ri = 0.45;
  g.rj = 0.55;
  g.inv_rsum = 1.0 / (g.ri + g.rj);
  g.delta = 0.013;
  g.dist = g.ri + g.rj - g.delta;
  g.meff = 0.4;
  g.wi = g.wj = vec3::Zero();
  const double v = 1.1e-3, dt = 0.01;
  const double fn = prm.kn * g.delta, cap = prm.mu_s * fn, damp = prm.gamma_t * g.meff * v;
  vec3 u = vec3::Zero();

  g.vij = vec3(v, 0, 0);
  int stick_steps = 0;
  for (int k = 1; k <= 800; ++k) {
    const auto c = law.evaluate(g, u, dt);
    CHECK(c.normal_force == doctest::Approx(fn).epsilon(1e-14));
    const double trial = prm.kt * k * v * dt + damp;
    if (trial <= cap) { // sticking: spring-dashpot force, spring = accumulated displacement
      ++stick_steps;
      CHECK(c.force_i.x() == doctest::Approx(-trial).epsilon(1e-12));
      CHECK(u.x() == doctest::Approx(k * v * dt).epsilon(1e-12));
    } else { // sliding at the cap, spring consistent with the capped force
      CHECK(c.force_i.x() == doctest::Approx(-cap).epsilon(1e-12));
      CHECK(u.x() == doctest::Approx((cap - damp) / prm.kt).epsilon(1e-12));
    }
    CHECK(c.force_i.y() == 0.0);
    CHECK(c.force_i.z() == doctest::Approx(fn).epsilon(1e-14));
  }
  CHECK(stick_steps == static_cast<int>(std::floor((cap - damp) / (prm.kt * v * dt))));
  CHECK(stick_steps > 100); // both regimes visited

  g.vij = vec3(-v, 0, 0);
  int unload_steps = 0;
  for (int k = 1; k <= 1500; ++k) {
    const auto c = law.evaluate(g, u, dt);
    const double trial = -cap + 2.0 * damp + prm.kt * k * v * dt;
    if (trial <= cap) {
      ++unload_steps;
      CHECK(c.force_i.x() == doctest::Approx(trial).epsilon(1e-10));
    } else {
      CHECK(c.force_i.x() == doctest::Approx(cap).epsilon(1e-12));
    }
  }
  CHECK(unload_steps == static_cast<int>(std::floor(2.0 * (cap - damp) / (prm.kt * v * dt))));
}

TEST_CASE("tangential force and torques from spin follow the lever arms") {
  // Sphere i spins on top of sphere j (n = e_z, j -> i): the contact point of i moves with
  // w_i x (-l_i n), the friction force opposes it, the torques are -l n x f_t on both spheres and
  // the spin is braked.
  for (auto lever : {gdem::lever_arm::proportional, gdem::lever_arm::radius}) {
    gdem::hooke<double>::params prm;
    prm.gamma_t = 0.2;
    prm.mu_s = 0.5;
    prm.lever = lever;
    const gdem::hooke<double> law(prm);
    gdem::contact_geometry<double> g{};
    g.n = vec3(0, 0, 1);
    g.ri = 0.45;
    g.rj = 0.55;
    g.inv_rsum = 1.0 / (g.ri + g.rj);
    g.delta = 0.02;
    g.dist = g.ri + g.rj - g.delta;
    g.meff = 0.35;
    g.vij = vec3::Zero();
    g.wi = vec3(0, 0.03, 0);
    g.wj = vec3(0.01, 0, 0);
    const double li = lever == gdem::lever_arm::proportional ? g.dist * g.ri / (g.ri + g.rj) : g.ri;
    const double lj = lever == gdem::lever_arm::proportional ? g.dist * g.rj / (g.ri + g.rj) : g.rj;
    const vec3 vt = -(li * g.wi + lj * g.wj).cross(g.n);
    vec3 u = vec3::Zero();
    const double dt = 0.05;
    const auto c = law.evaluate(g, u, dt);
    const vec3 ft_expected = -prm.kt * vt * dt - prm.gamma_t * g.meff * vt; // below the cap
    REQUIRE(ft_expected.norm() < prm.mu_s * prm.kn * g.delta);
    const vec3 ft = c.force_i - c.normal_force * g.n;
    CHECK((ft - ft_expected).norm() < 1e-15);
    CHECK((u - vt * dt).norm() < 1e-16);
    CHECK((c.torque_i + li * g.n.cross(ft)).norm() < 1e-16);
    CHECK((c.torque_j + lj * g.n.cross(ft)).norm() < 1e-16);
    CHECK(c.torque_i.dot(g.wi) < 0.0); // braking
    CHECK(c.torque_j.dot(g.wj) < 0.0);
  }
}

namespace {
/// Run an oblique collision to separation; for every step in contact, check the Coulomb cap and
/// count the steps at the cap. Returns {steps in contact, steps at the cap}.
template <class Sim>
std::pair<int, int> oblique_collision_checks(Sim& sim, double mu_s) {
  const auto& p = sim.state();
  int in_contact = 0, at_cap = 0;
  bool touched = false;
  for (int k = 0; k < 100000; ++k) {
    sim.step();
    const vec3 r = branch(sim);
    const vec3 n = r.normalized();
    if (p.radius[0] + p.radius[1] - r.norm() <= 0) {
      CHECK(p.f[0].norm() == 0.0);
      if (touched)
        break;
      continue;
    }
    touched = true;
    ++in_contact;
    const double fn = p.f[0].dot(n);
    const vec3 ft = p.f[0] - fn * n;
    CHECK(ft.norm() <= mu_s * std::abs(fn) * (1.0 + 1e-12) + 1e-300);
    if (ft.norm() >= mu_s * std::abs(fn) * (1.0 - 1e-12))
      ++at_cap;
    CHECK((p.f[0] + p.f[1]).norm() <= 1e-16 * p.f[0].norm());
  }
  CHECK(touched);
  return {in_contact, at_cap};
}
} // namespace

TEST_CASE_TEMPLATE_DEFINE("oblique collisions with friction: |f_t| <= mu_s |F_n| at every step",
                          Law, oblique_friction) {
  std::mt19937_64 gen(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int contact_steps = 0, cap_steps = 0;
  for (int trial = 0; trial < 24; ++trial) {
    const double mu_s = trial % 3 == 0 ? 0.05 : (trial % 3 == 1 ? 0.3 : 1.0);
    const double damping = trial % 2 == 0 ? 0.5 : 0.0;
    const double d1 = 0.9 + 0.2 * (0.5 + 0.5 * u(gen)), d2 = 0.9 + 0.2 * (0.5 + 0.5 * u(gen));
    // Normal approach speed 0.05 and a tangential velocity of 0.02-5 times it, random spins.
    const vec3 n = vec3(u(gen), u(gen), u(gen)).normalized();
    vec3 t = n.cross(vec3(u(gen), u(gen), u(gen))).normalized();
    const double vn = 0.05, ratio = std::pow(10.0, -1.7 + 2.4 * (0.5 + 0.5 * u(gen)));
    const vec3 vrel = -vn * n + ratio * vn * t;
    const vec3 w1 = 0.05 * vec3(u(gen), u(gen), u(gen)), w2 = 0.05 * vec3(u(gen), u(gen), u(gen));
    auto sim = two_spheres(friction_law<Law>(mu_s, damping), 0.02, (0.5 * (d1 + d2) + 0.01) * n,
                           vrel, d1, d2, w1, w2);
    const auto [in_contact, at_cap] = oblique_collision_checks(sim, mu_s);
    contact_steps += in_contact;
    cap_steps += at_cap;
  }
  // Both regimes occur, so the cap check is not vacuous.
  INFO("steps in contact ", contact_steps, ", at the cap ", cap_steps);
  CHECK(cap_steps > contact_steps / 10);
  CHECK(cap_steps < contact_steps * 9 / 10);
}
TEST_CASE_TEMPLATE_APPLY(oblique_friction, gdem_test::frictional_laws);

TEST_CASE("oblique collision, gross sliding: tangential impulse is mu_s times the normal one") {
  // Elastic normal law (e_n = 1) and a tangential speed above the sticking limit: the contact
  // slides throughout, so J_t = mu_s J_n = 2 mu_s me v_n and the contact-point slip velocity drops
  // by J_t (1/me + R_1^2/I_1 + R_2^2/I_2) (rigid-body impact theory, spheres I = m d^2/10).
  // Speeds are tiny so that the pair barely rotates during the contact (error ~ v_t tc / d).
  const double vn = 1e-6, mu_s = 0.1;
  for (const auto& [d1_, d2_] : {std::pair{1.0, 1.0}, std::pair{0.9, 1.1}}) {
    const double d1 = d1_, d2 = d2_; // plain locals: INFO's lambda captures them
    gdem::hooke<double>::params prm;
    prm.mu_s = mu_s;
    prm.gamma_t = 0.1;
    const double tc = gdem::calibrate_hooke<double>(mu_s, 1, 1, 0.0).tc;
    auto sim = two_spheres(gdem::hooke<double>(prm), 0.01 * tc,
                           vec3(0, 0, 0.5 * (d1 + d2) + 0.3 * vn), vec3(2.0 * vn, 0, -vn), d1, d2);
    const auto& p = sim.state();
    const double me = p.mass[0] * p.mass[1] / (p.mass[0] + p.mass[1]);
    const double compliance = 1.0 / me + p.radius[0] * p.radius[0] / p.inertia[0] +
                              p.radius[1] * p.radius[1] / p.inertia[1];
    const vec3 v_before = p.v[0] - p.v[1];
    const auto [in_contact, at_cap] = oblique_collision_checks(sim, mu_s);
    CHECK(at_cap == in_contact); // sliding at every step
    const vec3 n = vec3(0, 0, 1);
    const vec3 impulse = me * (p.v[0] - p.v[1] - v_before);
    const double jn = impulse.dot(n), jt = -impulse.x();
    const vec3 vr = p.v[0] - p.v[1];
    const double slip_after = vr.x() - (p.radius[0] * p.w[0] + p.radius[1] * p.w[1]).cross(n).x();
    INFO("d = ", d1, ", ", d2, ": J_n/(2 me vn) = ", jn / (2 * me * vn), ", J_t/J_n = ", jt / jn,
         ", slip after = ", slip_after / vn, " vn");
    CHECK(jn == doctest::Approx(2.0 * me * vn).epsilon(1e-4));
    CHECK(jt / jn == doctest::Approx(mu_s).epsilon(1e-3));
    CHECK(slip_after == doctest::Approx(2.0 * vn - mu_s * jn * compliance).epsilon(1e-3));
    // Spins from the torques -l n x f_t: both spheres roll the same way, w_y = R_i J_t / I_i.
    CHECK(p.w[0].y() == doctest::Approx(p.radius[0] * jt / p.inertia[0]).epsilon(1e-3));
    CHECK(p.w[1].y() == doctest::Approx(p.radius[1] * jt / p.inertia[1]).epsilon(1e-3));
  }
}

TEST_CASE("oblique collision, sticking: the tangential spring oscillates at sqrt(7/2) omega_n") {
  // With a friction coefficient too large to be reached and no tangential damping, the contact
  // point sticks: the slip velocity u' obeys u'' = -kt (1/me + R^2/I + R^2/I) u = -(7/2)(kt/me) u
  // for equal spheres, so after the normal contact time pi sqrt(me/kn) it is
  // cos(pi sqrt(7/2)) times its initial value. The tangential spring is cut when the contact
  // opens, a first-order error in dt; dt = tc/1000 keeps it below 2e-3.
  const double vn = 1e-6;
  const double tc = pi * std::sqrt(0.5);
  gdem::hooke<double>::params prm;
  prm.mu_s = 1e6;
  auto sim = two_spheres(gdem::hooke<double>(prm), tc / 1000, vec3(0, 0, 1.0 + 0.3 * vn),
                         vec3(0.2 * vn, 0, -vn));
  const auto [in_contact, at_cap] = oblique_collision_checks(sim, prm.mu_s);
  CHECK(at_cap == 0);
  CHECK(in_contact == doctest::Approx(1000).epsilon(0.002));
  const auto& p = sim.state();
  const vec3 n = branch(sim).normalized();
  const vec3 vr = p.v[0] - p.v[1];
  const double slip =
      (vr - vr.dot(n) * n - (p.radius[0] * p.w[0] + p.radius[1] * p.w[1]).cross(n)).x();
  INFO("slip ratio ", slip / (0.2 * vn), " vs ", std::cos(pi * std::sqrt(3.5)));
  CHECK(std::abs(slip / (0.2 * vn) - std::cos(pi * std::sqrt(3.5))) < 2e-3);
}

TEST_CASE("LAMMPS lever arms (l = R) conserve angular momentum only to O(delta/d)") {
  const auto cal = gdem::calibrate_hooke<double>(0.3);
  const vec3 n = vec3(0.3, 0.4, 0.9).normalized();
  double dl[2] = {0, 0};
  for (int mode = 0; mode < 2; ++mode) {
    const auto lever = mode == 0 ? gdem::lever_arm::proportional : gdem::lever_arm::radius;
    auto sim = two_spheres(gdem::hooke<double>(gdem::to_hooke_params(cal, lever)), cal.dt, 1.01 * n,
                           vec3(0.02, 0.01, -0.05), 0.9, 1.1, vec3(0.1, -0.2, 0.05),
                           vec3(-0.03, 0.02, 0.1));
    const vec3 l0 = pair_angular_momentum(sim);
    double max_overlap = 0;
    for (int k = 0; k < 200; ++k) {
      sim.step();
      max_overlap = std::max(max_overlap, 1.0 - branch(sim).norm());
      dl[mode] = std::max(dl[mode], (pair_angular_momentum(sim) - l0).norm() / l0.norm());
    }
    if (mode == 1) {
      INFO("l = R: max |dL|/L = ", dl[1], ", max overlap ", max_overlap);
      CHECK(dl[1] > 1e-3 * max_overlap);
      CHECK(dl[1] < max_overlap);
    }
  }
  CHECK(dl[0] < 1e-12);
}

// ---- Hertz–Mindlin and frictionless
// ---------------------------------------------------------------

TEST_CASE("Hertz head-on elastic collision: contact time 2.94 delta_max / v0") {
  // F_n = K delta^(3/2), K = kn sqrt(R_eff): energy conservation gives
  // delta_max = (5 me v0^2 / (4 K))^(2/5) and t_c = 2 (delta_max / v0) int_0^1 (1 - x^(5/2))^(-1/2)
  // dx = (4/5) B(2/5, 1/2) delta_max / v0 = 2.9432 delta_max / v0; restitution 1.
  gdem::hertz_mindlin<double>::params prm;
  prm.mu_s = 0.3;
  const gdem::hertz_mindlin<double> law(prm);
  const double beta = std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
  for (const auto& [d1_, d2_, v0_] :
       {std::tuple{1.0, 1.0, 0.01}, std::tuple{1.0, 1.0, 0.1}, std::tuple{0.9, 1.1, 0.03}}) {
    const double d1 = d1_, d2 = d2_, v0 = v0_; // plain locals: INFO's lambda captures them
    const double m1 = density * pi * d1 * d1 * d1 / 6, m2 = density * pi * d2 * d2 * d2 / 6;
    const double me = m1 * m2 / (m1 + m2), reff = 0.25 * d1 * d2 / (0.5 * (d1 + d2));
    const double k = prm.kn * std::sqrt(reff);
    const double delta_max = std::pow(1.25 * me * v0 * v0 / k, 0.4);
    const double tc = 0.8 * beta * delta_max / v0;
    auto sim =
        two_spheres(law, tc / 400, vec3(0.5 * (d1 + d2) + 0.2 * v0, 0, 0), vec3(-v0, 0, 0), d1, d2);
    const double e0 = sim.energy();
    const auto res = gdem::measure_collision(sim);
    REQUIRE(res.completed);
    INFO("v0 = ", v0, ": tc ", res.contact_time, " vs ", tc, ", e ", res.restitution,
         ", delta_max ", res.max_overlap, " vs ", delta_max);
    CHECK(res.contact_time == doctest::Approx(tc).epsilon(1e-4));
    CHECK(res.restitution == doctest::Approx(1.0).epsilon(1e-4));
    CHECK(res.max_overlap == doctest::Approx(delta_max).epsilon(1e-4));
    CHECK(sim.energy() == doctest::Approx(e0).epsilon(1e-6));
  }
}

TEST_CASE_TEMPLATE_DEFINE("the elastic normal force is minus the derivative of the contact energy",
                          Law, elastic_force_gradient) {
  const Law law{};
  gdem::contact_geometry<double> g{};
  g.n = vec3(0, 1, 0);
  g.ri = 0.47;
  g.rj = 0.52;
  g.inv_rsum = 1.0 / (g.ri + g.rj);
  g.meff = 0.4;
  g.vij = g.wi = g.wj = vec3::Zero();
  auto energy_at = [&](double delta) {
    gdem::contact_geometry<double> gg = g;
    gg.delta = delta;
    gg.dist = g.ri + g.rj - delta;
    return law.energy(gg, gdem::contact_history<Law>::zero());
  };
  for (double delta : {1e-4, 3e-3, 0.02, 0.08}) {
    g.delta = delta;
    g.dist = g.ri + g.rj - delta;
    auto h = gdem::contact_history<Law>::zero();
    const auto c = law.evaluate(g, h, 0.01);
    const double hstep = 1e-4 * delta;
    const double de = (energy_at(delta + hstep) - energy_at(delta - hstep)) / (2 * hstep);
    CHECK(c.normal_force == doctest::Approx(de).epsilon(1e-7));
    CHECK((c.force_i - c.normal_force * g.n).norm() == 0.0);
    CHECK(c.normal_force > 0.0);
  }
}
TEST_CASE_TEMPLATE_APPLY(elastic_force_gradient, gdem_test::all_laws);

TEST_CASE("Hertz–Mindlin scales every coefficient by sqrt(delta R_eff)") {
  gdem::hertz_mindlin<double>::params hp;
  hp.kn = 2.0;
  hp.kt = 1.5;
  hp.gamma_n = 0.4;
  hp.gamma_t = 0.3;
  hp.mu_s = 10.0; // no capping
  gdem::hooke<double>::params kp;
  gdem::contact_geometry<double> g{};
  g.n = vec3(1, 0, 0);
  g.ri = 0.5;
  g.rj = 0.4;
  g.inv_rsum = 1.0 / (g.ri + g.rj);
  g.delta = 0.03;
  g.dist = g.ri + g.rj - g.delta;
  g.meff = 0.3;
  g.vij = vec3(-0.02, 0.01, 0.005);
  g.wi = vec3(0.1, 0.0, -0.2);
  g.wj = vec3(0.0, 0.3, 0.1);
  const double poly = std::sqrt(g.delta * g.ri * g.rj / (g.ri + g.rj));
  kp.kn = hp.kn * poly;
  kp.kt = hp.kt * poly;
  kp.gamma_n = hp.gamma_n * poly;
  kp.gamma_t = hp.gamma_t * poly;
  kp.mu_s = hp.mu_s;
  vec3 uh = vec3(0, 0.001, -0.002), uk = uh;
  for (int k = 0; k < 5; ++k) {
    const auto ch = gdem::hertz_mindlin<double>(hp).evaluate(g, uh, 0.05);
    const auto ck = gdem::hooke<double>(kp).evaluate(g, uk, 0.05);
    CHECK((ch.force_i - ck.force_i).norm() < 1e-15);
    CHECK((ch.torque_i - ck.torque_i).norm() < 1e-15);
    CHECK((ch.torque_j - ck.torque_j).norm() < 1e-15);
    CHECK((uh - uk).norm() < 1e-15);
    CHECK(ch.normal_force ==
          doctest::Approx(poly * (hp.kn * g.delta + hp.gamma_n * g.meff * 0.02)));
  }
}

TEST_CASE("frictionless law: same normal collision as Hooke, no torque, no history") {
  const auto cal = gdem::calibrate_hooke<double>(0.0);
  const gdem::frictionless<double> law({cal.kn, cal.gamma_n});
  {
    const double v0 = 0.01;
    auto sim = two_spheres(law, cal.dt, vec3(1.0 + 0.3 * v0, 0, 0), vec3(-v0, 0, 0));
    const auto res = gdem::measure_collision(sim);
    REQUIRE(res.completed);
    const auto ref = head_on(0.5, 0.02, v0);
    CHECK(res.contact_time == doctest::Approx(ref.contact_time).epsilon(1e-12));
    CHECK(res.restitution == doctest::Approx(ref.restitution).epsilon(1e-12));
    CHECK(std::abs(res.contact_time / cal.tc - 1.0) < 0.01);
    CHECK(std::abs(res.restitution / cal.e_n - 1.0) < 0.01);
  }
  {
    // Oblique, with spins: a central force leaves spins alone and conserves me r x v.
    const vec3 w1(0.1, -0.2, 0.3), w2(0.0, 0.2, -0.1);
    auto sim =
        two_spheres(law, cal.dt, vec3(0.6, 0.8, 0.1), vec3(-0.03, -0.05, 0.02), 0.95, 1.05, w1, w2);
    const vec3 l0 = pair_angular_momentum(sim);
    int contact_steps = 0;
    for (int k = 0; k < 400; ++k) {
      sim.step();
      contact_steps += sim.contact_count() > 0 ? 1 : 0;
      const auto& p = sim.state();
      CHECK(p.w[0] == w1);
      CHECK(p.w[1] == w2);
      CHECK(p.torque[0].norm() == 0.0);
      CHECK((pair_angular_momentum(sim) - l0).norm() < 1e-12 * l0.norm());
      if (sim.contact_count() > 0) {
        const vec3 n = branch(sim).normalized();
        CHECK(p.f[0].cross(n).norm() < 1e-15 * p.f[0].norm());
      }
    }
    CHECK(contact_steps > 10);
    CHECK(sim.history().active_count() == 0);
    static_assert(!gdem::frictionless<double>::has_history);
    static_assert(!gdem::frictionless<double>::needs_spin);
  }
}
