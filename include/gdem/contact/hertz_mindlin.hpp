// gdem/contact/hertz_mindlin.hpp — Hertz–Mindlin with tangential history (LAMMPS pair
// gran/hertz/history form; docs/theory.md §2, "Variants").
//
// As `hooke`, with kn, kt, gamma_n and gamma_t all multiplied by sqrt(delta R_eff),
// R_eff = R_i R_j / (R_i + R_j):
//   F_n = sqrt(delta R_eff) (kn delta - gamma_n me v_ij . n)
//   f_t = -sqrt(delta R_eff) (kt u_t + gamma_t me v_t), capped at mu_s |F_n|.
// Parameters: kn, kt [force/length^2]; gamma_n, gamma_t [1/(time length)]; mu_s [-].
// Time-step check: the contact stiffness grows with overlap; `max_frequency` uses the stiffness at
// a design overlap delta_max = max_overlap_fraction * R_eff (default 5%).
// The force pass follows the protocol described in hooke.hpp (touching pairs only, spring zeroed
// on opening, evaluate_lane in vectorised batches, spins and torques).
#pragma once

#include "gdem/contact/concepts.hpp"

#include <algorithm>
#include <cmath>

namespace gdem {

template <scalar T = double>
struct hertz_mindlin {
  using scalar_type = T;
  using history_type = vec3<T>;
  static constexpr bool has_history = true;
  static constexpr bool needs_spin = true;
  static constexpr const char* name = "hertz_mindlin";

  struct params {
    T kn = 1;
    T kt = 1;
    T gamma_n = 0;
    T gamma_t = 0;
    T mu_s = 0;
    lever_arm lever = lever_arm::proportional;
    T max_overlap_fraction = T(0.05);
  };

  hertz_mindlin() = default;
  explicit hertz_mindlin(const params& p) : p_(p) {
    detail::require(p.kn > T(0), "contact.kn", "normal stiffness must be > 0");
    detail::require(p.kt >= T(0), "contact.kt", "tangential stiffness must be >= 0");
    detail::require(p.gamma_n >= T(0), "contact.gamma_n", "normal damping rate must be >= 0");
    detail::require(p.gamma_t >= T(0), "contact.gamma_t", "tangential damping rate must be >= 0");
    detail::require(p.mu_s >= T(0), "contact.friction", "mu_s must be >= 0");
    detail::require(p.max_overlap_fraction > T(0) && p.max_overlap_fraction < T(1),
                    "contact.max_overlap_fraction", "must be in (0, 1)");
  }
  [[nodiscard]] const params& parameters() const noexcept { return p_; }

  GDEM_ALWAYS_INLINE contact_result<T> evaluate(const contact_geometry<T>& g, history_type& u,
                                                T dt) const noexcept {
    return evaluate_as_lane(*this, g, u, dt);
  }

  /// The model above on one lane (the force loop's vectorised path; see lane_contact_law).
  GDEM_ALWAYS_INLINE void evaluate_lane(contact_lane<T>& c, T dt) const noexcept {
    const T poly = std::sqrt(c.delta * c.ri * c.rj * c.inv_rsum);
    const T vn = c.vx * c.nx + c.vy * c.ny + c.vz * c.nz;
    c.fn = poly * (p_.kn * c.delta - p_.gamma_n * c.meff * vn);
    T li, lj;
    lever_arms(c, p_.lever, li, lj);
    const T kt = poly * p_.kt;
    const T inv_kt = p_.kt > T(0) ? T(1) / kt : T(0);
    cundall_strack(c, vn, li, lj, dt, kt, inv_kt, poly * p_.gamma_t * c.meff,
                   p_.mu_s * std::abs(c.fn));
  }

  /// Elastic energy: (2/5) kn sqrt(R_eff) delta^(5/2) + (1/2) kt sqrt(delta R_eff) |u_t|^2.
  [[nodiscard]] T energy(const contact_geometry<T>& g, const history_type& u) const noexcept {
    const T reff = g.ri * g.rj / (g.ri + g.rj);
    const T poly = std::sqrt(g.delta * reff);
    return T(0.4) * p_.kn * poly * g.delta * g.delta + T(0.5) * poly * p_.kt * u.squaredNorm();
  }

  static bool is_active(const history_type& u) noexcept { return u.squaredNorm() != T(0); }
  static history_type reversed(const history_type& u) noexcept { return -u; }

  /// Fastest mode at the design overlap: normal stiffness (3/2) kn sqrt(delta R_eff).
  [[nodiscard]] T max_frequency(T me_min, T reff_max) const noexcept {
    const T poly = reff_max * std::sqrt(p_.max_overlap_fraction);
    const T wn2 = T(1.5) * p_.kn * poly / me_min;
    const T wt2 = T(3.5) * p_.kt * poly / me_min;
    return std::sqrt(std::max(wn2, wt2));
  }

private:
  params p_{};
};

static_assert(lane_contact_law<hertz_mindlin<double>> && lane_contact_law<hertz_mindlin<float>>);

} // namespace gdem
