// Binary collisions against closed forms and references (docs/theory.md §1, §2, §4): the
// calibration, head-on collisions against the damped-oscillator solution, the convergence
// orders in dt and a Boost.odeint dopri5 reference.
#include "support/collision.hpp"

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

TEST_CASE("calibration reproduces docs/theory.md §1 numbers") {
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
  const double tc = 2.2285, e_n = 0.7788; // docs/theory.md §1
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
  // conservative step is time reversible and second order (docs/theory.md §4, "Integrator").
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
