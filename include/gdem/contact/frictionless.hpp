// gdem/contact/frictionless.hpp — frictionless Hookean spring-dashpot (docs/theory.md §2).
//
// F_n = kn delta - gamma_n me (v_ij . n), force on i F_n n; no tangential force, no torque and
// no history (the kernel skips spins and history storage for this law).
// Parameters: kn [force/length], gamma_n [1/time] (multiplied by the pair's effective mass).
// The force pass (see hooke.hpp for the protocol) evaluates touching pairs only (d < R_i + R_j)
// through evaluate_lane; has_history = needs_spin = false skip the history and the spin loads,
// the torque scatter and the touched flags.
#pragma once

#include "gdem/contact/concepts.hpp"

#include <cmath>

namespace gdem {

/// Frictionless Hookean spring-dashpot: mu_s = 0, no tangential force, no history, no torque.
template <scalar T = double>
struct frictionless {
  using scalar_type = T;
  using history_type = no_history;
  static constexpr bool has_history = false;
  static constexpr bool needs_spin = false;
  static constexpr const char* name = "frictionless";

  struct params {
    T kn = 1;
    T gamma_n = 0;
  };

  frictionless() = default;
  explicit frictionless(const params& p) : p_(p) {
    detail::require(p.kn > T(0), "contact.kn", "normal stiffness must be > 0");
    detail::require(p.gamma_n >= T(0), "contact.gamma_n", "normal damping rate must be >= 0");
  }
  [[nodiscard]] const params& parameters() const noexcept { return p_; }

  GDEM_ALWAYS_INLINE contact_result<T> evaluate(const contact_geometry<T>& g, history_type& h,
                                                T dt) const noexcept {
    return evaluate_as_lane(*this, g, h, dt);
  }
  /// The model above on one lane (the force loop's vectorised path; see lane_contact_law).
  GDEM_ALWAYS_INLINE void evaluate_lane(contact_lane<T>& c, T) const noexcept {
    c.fn = p_.kn * c.delta - p_.gamma_n * c.meff * (c.vx * c.nx + c.vy * c.ny + c.vz * c.nz);
    c.fx = c.fn * c.nx;
    c.fy = c.fn * c.ny;
    c.fz = c.fn * c.nz;
    c.tix = c.tiy = c.tiz = c.tjx = c.tjy = c.tjz = T(0);
  }
  [[nodiscard]] T energy(const contact_geometry<T>& g, const history_type&) const noexcept {
    return T(0.5) * p_.kn * g.delta * g.delta;
  }
  static bool is_active(const history_type&) noexcept { return false; }
  static history_type reversed(const history_type& h) noexcept { return h; }
  [[nodiscard]] T max_frequency(T me_min, T) const noexcept { return std::sqrt(p_.kn / me_min); }

private:
  params p_{};
};

static_assert(lane_contact_law<frictionless<double>> && lane_contact_law<frictionless<float>>);

} // namespace gdem
