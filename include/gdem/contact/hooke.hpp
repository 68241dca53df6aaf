// gdem/contact/hooke.hpp — linear spring-dashpot with Cundall–Strack tangential history
// (LAMMPS pair gran/hooke/history form): the paper's contact law and the commented prototype of
// the ContactLaw concept (gdem/contact/concepts.hpp).
//
// Model (docs/theory.md §2), for a touching pair with overlap delta > 0, normal n (j -> i),
// relative velocity v_ij = v'_i - v'_j + L r_ij and effective mass me:
//   v_n = (v_ij . n) n,   v_t = v_ij - v_n - (l_i w_i + l_j w_j) x n
//   F_n = kn delta - gamma_n me (v_ij . n)                    (not clipped at zero)
//   u_t += v_t dt;  u_t -= (u_t . n) n                         (projection onto the new plane)
//   f_t = -kt u_t - gamma_t me v_t
//   if |f_t| > mu_s |F_n|:  f_t <- mu_s |F_n| f_t/|f_t|,  u_t = -(f_t + gamma_t me v_t)/kt
//   force on i: F_n n + f_t;  torques: -l_i n x f_t on i, -l_j n x f_t on j.
// Parameters (reduced units: length a, stiffness kn, mass of a mean sphere m):
//   kn, kt  [force/length];  gamma_n, gamma_t [1/time] (rates, multiplied by me as LAMMPS does);
//   mu_s    [-] sliding friction coefficient; lever arm convention (see concepts.hpp).
// History: the tangential spring u_t, stored for the pair as evaluated (i, j); it changes sign when
// the pair is evaluated the other way round (`reversed`).
//
// The protocol the force pass follows with this law (integrate/detail/force_kernel.hpp): for each
// listed pair it tests |r_ij| < R_i + R_j (no reach_beyond_contact: hard spheres); a pair that
// stops touching has its spring zeroed (resets_history is not declared: true). For a touching pair
// it loads u_t and, because needs_spin, the spins, fills a contact_lane and calls evaluate_lane
// (64 pairs per batch, vectorised; evaluate() is the same computation for one contact), then
// stores u_t back, adds the force and torques to i and j and r_ij (x) F to the virial. The step's
// forces advance u_t by dt; computing the forces of a given state passes dt = 0 and keeps u_t.
#pragma once

#include "gdem/contact/concepts.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace gdem {

template <scalar T = double>
struct hooke {
  using scalar_type = T;
  using history_type = vec3<T>;
  static constexpr bool has_history = true;
  static constexpr bool needs_spin = true;
  static constexpr const char* name = "hooke";

  struct params {
    T kn = 1;
    T kt = 1;
    T gamma_n = 0;
    T gamma_t = 0;
    T mu_s = 0;
    lever_arm lever = lever_arm::proportional;
  };

  hooke() = default;
  explicit hooke(const params& p) : p_(p), inv_kt_(p.kt > T(0) ? T(1) / p.kt : T(0)) {
    validate(p_);
  }

  static void validate(const params& p) {
    detail::require(p.kn > T(0), "contact.kn", "normal stiffness must be > 0");
    detail::require(p.kt >= T(0), "contact.kt", "tangential stiffness must be >= 0");
    detail::require(p.gamma_n >= T(0), "contact.gamma_n", "normal damping rate must be >= 0");
    detail::require(p.gamma_t >= T(0), "contact.gamma_t", "tangential damping rate must be >= 0");
    detail::require(p.mu_s >= T(0), "contact.friction", "mu_s must be >= 0");
  }

  [[nodiscard]] const params& parameters() const noexcept { return p_; }

  GDEM_ALWAYS_INLINE contact_result<T> evaluate(const contact_geometry<T>& g, history_type& u,
                                                T dt) const noexcept {
    return evaluate_as_lane(*this, g, u, dt);
  }

  /// The model above on one lane (the force loop's vectorised path; see lane_contact_law).
  GDEM_ALWAYS_INLINE void evaluate_lane(contact_lane<T>& c, T dt) const noexcept {
    const T vn = c.vx * c.nx + c.vy * c.ny + c.vz * c.nz;
    c.fn = p_.kn * c.delta - p_.gamma_n * c.meff * vn;
    T li, lj;
    lever_arms(c, p_.lever, li, lj);
    cundall_strack(c, vn, li, lj, dt, p_.kt, inv_kt_, p_.gamma_t * c.meff,
                   p_.mu_s * std::abs(c.fn));
  }

  /// Elastic energy stored in the contact: kn delta^2/2 + kt |u_t|^2/2.
  [[nodiscard]] T energy(const contact_geometry<T>& g, const history_type& u) const noexcept {
    return T(0.5) * p_.kn * g.delta * g.delta + T(0.5) * p_.kt * u.squaredNorm();
  }

  static bool is_active(const history_type& u) noexcept { return u.squaredNorm() != T(0); }
  static history_type reversed(const history_type& u) noexcept { return -u; }

  /// Fastest angular frequency of a contact of the lightest pair, effective mass `me_min`
  /// (docs/theory.md §1): normal sqrt(kn/me); with rotation the tangential mode of solid spheres
  /// is sqrt(7/2 kt/me). The radius argument is unused by this linear law.
  [[nodiscard]] T max_frequency(T me_min, T /*reff_max*/) const noexcept {
    const T wn2 = p_.kn / me_min;
    const T wt2 = T(3.5) * p_.kt / me_min;
    return std::sqrt(std::max(wn2, wt2));
  }

private:
  params p_{};
  T inv_kt_ = 1; ///< 1/kt (0 when kt = 0)
};

/// Contact parameters of docs/theory.md §1 from the dimensionless damping gamma_n tc.
template <scalar T = double>
struct hooke_calibration {
  T kn, kt, gamma_n, gamma_t, mu_s;
  T tc;  ///< collision time of two particles of mass m_ref (me = m_ref/2)
  T dt;  ///< time step: dt_over_tc * tc
  T e_n; ///< normal restitution of the reference pair, exp(-gamma_n tc / 2)
};

/// tc = pi / sqrt(kn/me - gamma_n^2/4) with gamma_n = g / tc  =>  tc = sqrt((pi^2 + g^2/4) me/kn).
/// Defaults give the paper's set-up: tc = 2.228464, gamma_n = 0.224370, dt = 0.0445693, e_n =
/// 0.7788.
template <scalar T = double>
hooke_calibration<T> calibrate_hooke(T mu_s = T(0.3), T kn = T(1), T m_ref = T(1),
                                     T gamma_n_tc = T(0.5), T kt_over_kn = T(1),
                                     T gamma_t_over_gamma_n = T(0.5), T dt_over_tc = T(0.02)) {
  detail::require(kn > T(0), "contact.kn", "normal stiffness must be > 0");
  detail::require(m_ref > T(0), "particle.mass", "reference mass must be > 0");
  detail::require(mu_s >= T(0), "contact.friction", "mu_s must be >= 0");
  detail::require(gamma_n_tc >= T(0), "contact.gamma_n_tc", "must be >= 0");
  detail::require(kt_over_kn >= T(0), "contact.kt_over_kn", "must be >= 0");
  detail::require(dt_over_tc > T(0), "run.dt_over_tc", "must be > 0");
  const T pi = std::numbers::pi_v<T>;
  const T me = m_ref / T(2);
  const T tc = std::sqrt((pi * pi + gamma_n_tc * gamma_n_tc / T(4)) * me / kn);
  const T gn = gamma_n_tc / tc;
  return {kn,
          kt_over_kn * kn,
          gn,
          gamma_t_over_gamma_n * gn,
          mu_s,
          tc,
          dt_over_tc * tc,
          std::exp(-gamma_n_tc / T(2))};
}

template <scalar T>
typename hooke<T>::params to_hooke_params(const hooke_calibration<T>& c,
                                          lever_arm lever = lever_arm::proportional) {
  return {c.kn, c.kt, c.gamma_n, c.gamma_t, c.mu_s, lever};
}

static_assert(lane_contact_law<hooke<double>> && lane_contact_law<hooke<float>>);

} // namespace gdem
