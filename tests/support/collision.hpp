// Two-sphere collisions for the tests: the closed-form damped head-on collision, the paper's
// Hooke law, friction laws with a given mu_s and damping, and a fitted convergence order.
#pragma once

#include "support/support.hpp"

#include <gdem/contact/hertz_mindlin.hpp>
#include <gdem/contact/hooke.hpp>
#include <gdem/measure/collision.hpp>

#include <cmath>
#include <numbers>
#include <utility>
#include <vector>

namespace gdem_test {

/// Closed-form head-on collision of the linear spring-dashpot (docs/theory.md §1): two spheres
/// with effective mass me approach at relative speed v0 from a gap g. The overlap obeys
/// delta'' + gamma_n delta' + (kn/me) delta = 0 while delta > 0 and is free flight otherwise.
struct damped_collision {
  double kn, me, gamma_n, v0, gap;
  [[nodiscard]] double omega_d() const { return std::sqrt(kn / me - 0.25 * gamma_n * gamma_n); }
  [[nodiscard]] double t_in() const { return gap / v0; }
  [[nodiscard]] double contact_time() const { return std::numbers::pi / omega_d(); }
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
inline double fitted_order(const std::vector<double>& dt, const std::vector<double>& err) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const auto n = static_cast<double>(dt.size());
  for (std::size_t k = 0; k < dt.size(); ++k) {
    const double x = std::log(dt[k]), y = std::log(err[k]);
    sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

/// The paper's Hooke law (kt = kn, gamma_t = gamma_n / 2, mu_s = 0.3) with a given gamma_n tc.
inline gdem::hooke<double> paper_law(double gamma_n_tc) {
  return gdem::hooke<double>(
      gdem::to_hooke_params(gdem::calibrate_hooke<double>(0.3, 1.0, 1.0, gamma_n_tc)));
}

/// Head-on collision of two mean spheres (m = 1, me = 1/2) with the paper's parameters.
inline gdem::collision_result<double> head_on(double gamma_n_tc, double dt_over_tc,
                                              double v0 = 0.01) {
  const auto cal = gdem::calibrate_hooke<double>(0.3, 1.0, 1.0, gamma_n_tc, 1.0, 0.5, dt_over_tc);
  auto sim =
      two_spheres(paper_law(gamma_n_tc), cal.dt, vec3(1.0 + 0.3 * v0, 0, 0), vec3(-v0, 0, 0));
  return gdem::measure_collision(sim);
}

template <class Law>
Law friction_law(double mu_s, double damping);

template <>
inline gdem::hooke<double> friction_law(double mu_s, double damping) {
  auto c = gdem::calibrate_hooke<double>(mu_s, 1.0, 1.0, damping);
  return gdem::hooke<double>(gdem::to_hooke_params(c));
}
template <>
inline gdem::hertz_mindlin<double> friction_law(double mu_s, double damping) {
  gdem::hertz_mindlin<double>::params p;
  p.kn = 4.0; // stiffer, so that a collision takes a few tc of the Hooke law
  p.kt = 4.0;
  p.gamma_n = damping;
  p.gamma_t = 0.5 * damping;
  p.mu_s = mu_s;
  return gdem::hertz_mindlin<double>(p);
}

} // namespace gdem_test
