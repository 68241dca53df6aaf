// Contact laws and the production step on binary collisions (THEORY.md sections 1-2):
// head-on collisions against the damped-oscillator solution and a Boost.odeint reference,
// convergence orders, Coulomb friction (cap, sticking, sliding), angular momentum, Hertz–Mindlin
// and frictionless basics.
#include "support.hpp"

#include <gdem/contact/frictionless.hpp>
#include <gdem/contact/hertz_mindlin.hpp>
#include <gdem/contact/hooke.hpp>
#include <gdem/integrate/odeint_adaptor.hpp>
#include <gdem/measure/collision.hpp>

#include <boost/numeric/odeint.hpp>
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <vector>

using namespace gdem_test;
namespace odeint = boost::numeric::odeint;
using std::numbers::pi;

namespace {

/// Closed-form head-on collision of the linear spring-dashpot (THEORY.md section 1): two spheres
/// with effective mass me approach at relative speed v0 from a gap g. The overlap obeys
/// delta'' + gamma_n delta' + (kn/me) delta = 0 while delta > 0 and is free flight otherwise.
struct damped_collision {
  double kn, me, gamma_n, v0, gap;
  [[nodiscard]] double omega_d() const { return std::sqrt(kn / me - 0.25 * gamma_n * gamma_n); }
  [[nodiscard]] double t_in() const { return gap / v0; }
  [[nodiscard]] double contact_time() const { return pi / omega_d(); }
  [[nodiscard]] double restitution() const { return std::exp(-0.5 * gamma_n * contact_time()); }
  /// Largest overlap, where delta' = 0: tan(omega_d tau) = 2 omega_d / gamma_n.
  [[nodiscard]] double max_overlap() const {
    const double w = omega_d(), tau = std::atan2(2.0 * w, gamma_n) / w;
    return v0 / w * std::exp(-0.5 * gamma_n * tau) * std::sin(w * tau);
  }
  /// Overlap and its rate at time t.
  [[nodiscard]] std::pair<double, double> overlap(double t) const {
    const double tau = t - t_in();
    if (tau <= 0)
      return {-gap + v0 * t, v0};
    if (tau >= contact_time())
      return {-restitution() * v0 * (tau - contact_time()), -restitution() * v0};
    const double w = omega_d(), decay = std::exp(-0.5 * gamma_n * tau);
    return {v0 / w * decay * std::sin(w * tau),
            v0 * decay * (std::cos(w * tau) - 0.5 * gamma_n / w * std::sin(w * tau))};
  }
};

/// Least-squares slope of log(err) against log(dt).
double fitted_order(const std::vector<double>& dt, const std::vector<double>& err) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const auto n = static_cast<double>(dt.size());
  for (std::size_t k = 0; k < dt.size(); ++k) {
    const double x = std::log(dt[k]), y = std::log(err[k]);
    sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

/// The paper's Hooke law (kt = kn, gamma_t = gamma_n / 2, mu_s = 0.3) with a given gamma_n tc.
gdem::hooke<double> paper_law(double gamma_n_tc) {
  return gdem::hooke<double>(
      gdem::to_hooke_params(gdem::calibrate_hooke<double>(0.3, 1.0, 1.0, gamma_n_tc)));
}

/// Head-on collision of two mean spheres (m = 1, me = 1/2) with the paper's parameters.
gdem::collision_result<double> head_on(double gamma_n_tc, double dt_over_tc, double v0 = 0.01) {
  const auto cal = gdem::calibrate_hooke<double>(0.3, 1.0, 1.0, gamma_n_tc, 1.0, 0.5, dt_over_tc);
  auto sim =
      two_spheres(paper_law(gamma_n_tc), cal.dt, vec3(1.0 + 0.3 * v0, 0, 0), vec3(-v0, 0, 0));
  return gdem::measure_collision(sim);
}

} // namespace

TEST_CASE("calibration reproduces THEORY.md section 1 numbers") {
  const auto cal = gdem::calibrate_hooke<double>();
  // tc = pi / sqrt(kn/me - gamma_n^2/4) with me = 1/2 and gamma_n tc = 1/2.
  CHECK(cal.tc == doctest::Approx(std::sqrt((pi * pi + 1.0 / 16.0) * 0.5)).epsilon(1e-14));
  CHECK(cal.tc == doctest::Approx(2.228464).epsilon(1e-6));
  CHECK(cal.gamma_n == doctest::Approx(0.224370).epsilon(1e-5));
  CHECK(cal.gamma_n * cal.tc == doctest::Approx(0.5).epsilon(1e-14));
  CHECK(cal.gamma_t == doctest::Approx(0.5 * cal.gamma_n).epsilon(1e-14));
  CHECK(cal.dt == doctest::Approx(0.0445693).epsilon(1e-5));
  CHECK(cal.e_n == doctest::Approx(0.778801).epsilon(1e-6));
  const damped_collision ref{1.0, 0.5, cal.gamma_n, 1.0, 0.0};
  CHECK(ref.contact_time() == doctest::Approx(cal.tc).epsilon(1e-13));
  CHECK(ref.restitution() == doctest::Approx(cal.e_n).epsilon(1e-13));
}

TEST_CASE("head-on collision: contact time and restitution of the paper's law") {
  const double tc = 2.2285, e_n = 0.7788; // THEORY.md section 1
  for (const auto& [dt_over_tc_, tol] : {std::pair{0.02, 0.01}, std::pair{0.01, 0.005}}) {
    const double dt_over_tc = dt_over_tc_; // a plain local: INFO's lambda captures it
    for (double v0 : {1e-3, 0.01, 0.1}) {  // the linear law's tc and e_n do not depend on speed
      const auto res = head_on(0.5, dt_over_tc, v0);
      INFO("dt/tc = ", dt_over_tc, ", v0 = ", v0, ": contact time ", res.contact_time,
           ", restitution ", res.restitution);
      REQUIRE(res.completed);
      CHECK(std::abs(res.contact_time / tc - 1.0) < tol);
      CHECK(std::abs(res.restitution / e_n - 1.0) < tol);
      // Measured (v0 = 0.01): errors -0.27 % / -0.18 % at 0.02 tc, -0.13 % / -0.10 % at 0.01 tc.
      const damped_collision exact{1.0, 0.5, 0.5 / tc, v0, 0.0};
      CHECK(std::abs(res.max_overlap / exact.max_overlap() - 1.0) < tol);
    }
  }
}

TEST_CASE("head-on collision: first order in dt with damping, second order without") {
  // Damping uses the half-step velocities, so the damped collision converges at first order; the
  // conservative step is time reversible and second order (THEORY.md section 4, "Integrator").
  const std::vector<double> dts{0.04, 0.02, 0.01, 0.005, 0.0025};
  for (double g : {0.5, 0.0}) {
    const damped_collision exact{1.0, 0.5, g / gdem::calibrate_hooke<double>(0.3, 1, 1, g).tc, 0.01,
                                 0.0};
    std::vector<double> err_tc, err_e;
    for (double f : dts) {
      const auto res = head_on(g, f);
      REQUIRE(res.completed);
      err_tc.push_back(std::abs(res.contact_time / exact.contact_time() - 1.0));
      err_e.push_back(std::abs(res.restitution / exact.restitution() - 1.0));
    }
    const double expected = g > 0 ? 1.0 : 2.0;
    for (std::size_t k = 1; k < dts.size(); ++k) {
      const double order = std::log2(err_tc[k - 1] / err_tc[k]);
      INFO("gamma_n tc = ", g, ", dt/tc = ", dts[k], ": contact-time error ", err_tc[k], ", order ",
           order);
      CHECK(std::abs(order - expected) < 0.15); // measured 1.01-1.10 damped, 2.000 undamped
    }
    if (g > 0) {
      const double order_e = fitted_order(dts, err_e);
      INFO("restitution errors ", err_e[0], " ... ", err_e.back(), ", fitted order ", order_e);
      CHECK(std::abs(order_e - 1.0) < 0.15); // measured 1.06
    } else {
      // Undamped: the restitution is 1 up to O(dt^2) (no first-order loss; measured <= 0.02 dt^2).
      for (std::size_t k = 0; k < dts.size(); ++k)
        CHECK(err_e[k] < 0.1 * dts[k] * dts[k]);
    }
  }
}

TEST_CASE("velocity Verlet agrees with a Boost.odeint dopri5 solution of the two-body problem") {
  // The same two-body equations (the production force kernel, through gdem::odeint_system) are
  // integrated by runge_kutta_dopri5 at 1e-12 tolerances; the reference itself is checked against
  // the closed-form solution, then the production step is compared with it along the trajectory.
  // Stated accuracy at dt = 0.02 tc: max trajectory error of the separation <= 5e-3 v0 tc and of
  // the relative velocity <= 1e-2 v0 (damped), <= 5e-4 v0 tc and <= 1e-3 v0 (undamped); the
  // errors fall at first (damped) and second (undamped) order as dt is halved.
  const double v0 = 0.01;
  for (double g : {0.5, 0.0}) {
    const auto cal = gdem::calibrate_hooke<double>(0.3, 1.0, 1.0, g, 1.0, 0.5, 0.02);
    const damped_collision exact{1.0, 0.5, cal.gamma_n, v0, 0.3 * v0};
    const auto law = paper_law(g);
    const double t_end = 2.0 * cal.tc; // the collision ends at 0.3 + tc
    const int samples = 50;

    auto ref_sim = two_spheres(law, cal.dt, vec3(1.0 + exact.gap, 0, 0), vec3(-v0, 0, 0));
    gdem::odeint_system<decltype(ref_sim)> system(ref_sim);
    auto x = system.pack();
    std::vector<double> times, ref_sep, ref_vel;
    for (int k = 0; k <= samples; ++k)
      times.push_back(t_end * k / samples);
    odeint::integrate_times(
        odeint::make_controlled(1e-12, 1e-12, odeint::runge_kutta_dopri5<std::vector<double>>{}),
        system, x, times.begin(), times.end(), 1e-3, [&](const std::vector<double>& s, double) {
          ref_sep.push_back(s[0] - s[3]); // x = [r_1 | r_2 | v_1 | v_2 | w_1 | w_2]
          ref_vel.push_back(s[6] - s[9]);
        });
    REQUIRE(ref_sep.size() == times.size());
    double ref_err = 0;
    for (std::size_t k = 0; k < times.size(); ++k) {
      const auto [delta, rate] = exact.overlap(times[k]);
      ref_err = std::max(ref_err, std::abs(ref_sep[k] - (1.0 - delta)) / (v0 * cal.tc));
      ref_err = std::max(ref_err, std::abs(ref_vel[k] + rate) / v0);
    }
    INFO("gamma_n tc = ", g, ": dopri5 vs closed form ", ref_err);
    CHECK(ref_err < 1e-7); // measured 1.3e-8 (damped), 8.8e-9 (undamped)

    std::vector<double> dts, err_sep, err_vel;
    for (int per_tc : {25, 50, 100, 200, 400}) {
      const double dt = cal.tc / per_tc;
      auto sim = two_spheres(law, dt, vec3(1.0 + exact.gap, 0, 0), vec3(-v0, 0, 0));
      const int per_sample = 2 * per_tc / samples;
      double es = 0, ev = 0;
      for (int k = 1; k <= samples; ++k) {
        sim.run(static_cast<std::uint64_t>(per_sample));
        CHECK(sim.time() == doctest::Approx(times[static_cast<std::size_t>(k)]).epsilon(1e-12));
        const auto& p = sim.state();
        es = std::max(es, std::abs(branch(sim)[0] - ref_sep[static_cast<std::size_t>(k)]));
        ev = std::max(ev, std::abs(p.v[0][0] - p.v[1][0] - ref_vel[static_cast<std::size_t>(k)]));
      }
      dts.push_back(dt);
      err_sep.push_back(es / (v0 * cal.tc));
      err_vel.push_back(ev / v0);
    }
    const double order_sep = fitted_order(dts, err_sep), order_vel = fitted_order(dts, err_vel);
    INFO("dt = 0.02 tc: separation error ", err_sep[1], " v0 tc, velocity error ", err_vel[1],
         " v0; fitted orders ", order_sep, " / ", order_vel);
    if (g > 0) {
      CHECK(err_sep[1] < 5e-3); // measured 2.3e-3
      CHECK(err_vel[1] < 1e-2); // measured 3.7e-3
      CHECK(std::abs(order_sep - 1.0) < 0.2);
      CHECK(std::abs(order_vel - 1.0) < 0.2);
    } else {
      CHECK(err_sep[1] < 5e-4); // measured 1.7e-4
      CHECK(err_vel[1] < 1e-3); // measured 3.7e-4
      CHECK(std::abs(order_sep - 2.0) < 0.2);
      CHECK(std::abs(order_vel - 2.0) < 0.3);
    }
  }
}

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
template <class Law>
Law friction_law(double mu_s, double damping);

template <>
gdem::hooke<double> friction_law(double mu_s, double damping) {
  auto c = gdem::calibrate_hooke<double>(mu_s, 1.0, 1.0, damping);
  return gdem::hooke<double>(gdem::to_hooke_params(c));
}
template <>
gdem::hertz_mindlin<double> friction_law(double mu_s, double damping) {
  gdem::hertz_mindlin<double>::params p;
  p.kn = 4.0; // stiffer, so that a collision takes a few tc of the Hooke law
  p.kt = 4.0;
  p.gamma_n = damping;
  p.gamma_t = 0.5 * damping;
  p.mu_s = mu_s;
  return gdem::hertz_mindlin<double>(p);
}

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

TEST_CASE_TEMPLATE("oblique collisions with friction: |f_t| <= mu_s |F_n| at every step", Law,
                   gdem::hooke<double>, gdem::hertz_mindlin<double>) {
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

TEST_CASE_TEMPLATE("isolated pair: total angular momentum is conserved to round-off", Law,
                   gdem::hooke<double>, gdem::hertz_mindlin<double>) {
  // With the proportional lever arms l_i + l_j = |r_ij| the spin torques cancel the orbital
  // torque r_ij x f_t exactly, kick by kick (THEORY.md section 2).
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 10; ++trial) {
    const double d1 = 1.0 + 0.1 * u(gen), d2 = 1.0 + 0.1 * u(gen);
    const vec3 n = vec3(u(gen), u(gen), u(gen)).normalized();
    const vec3 vrel = -0.05 * n + 0.04 * vec3(u(gen), u(gen), u(gen));
    const vec3 w1 = 0.1 * vec3(u(gen), u(gen), u(gen)), w2 = 0.1 * vec3(u(gen), u(gen), u(gen));
    auto sim = two_spheres(friction_law<Law>(trial % 2 ? 0.3 : 1.0, 0.5), 0.02,
                           (0.5 * (d1 + d2) + 0.01) * n, vrel, d1, d2, w1, w2);
    const vec3 l0 = pair_angular_momentum(sim);
    const vec3 p0 = sim.momentum();
    const auto& p = sim.state();
    const double scale = sim.state().mass[0] * vrel.norm() * d1 + p.inertia[0] * w1.norm() +
                         p.inertia[1] * w2.norm();
    double worst = 0;
    int contact_steps = 0;
    for (int k = 0; k < 600; ++k) {
      sim.step();
      contact_steps += sim.contact_count() > 0 ? 1 : 0;
      worst = std::max(worst, (pair_angular_momentum(sim) - l0).norm() / scale);
      CHECK((sim.momentum() - p0).norm() < 1e-15 * scale);
    }
    INFO("max |dL| / L = ", worst, " over ", contact_steps, " contact steps");
    CHECK(contact_steps > 10);
    // Round-off accumulates over the steps (positions are stored as reduced coordinates of a cell
    // 20 wide); measured <= 2.4e-13, against ~1e-4 with the l = R lever arms (next test).
    CHECK(worst < 1e-12);
    // The spins really changed: the test is not vacuous.
    CHECK((p.w[0] - w1).norm() > 1e-3 * w1.norm());
  }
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

TEST_CASE_TEMPLATE("the elastic normal force is minus the derivative of the contact energy", Law,
                   gdem::hooke<double>, gdem::hertz_mindlin<double>, gdem::frictionless<double>) {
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
