// gdem/ensemble/detail_barostat.hpp — the Parrinello–Rahman / Shinoda cell momentum shared by the
// stress-controlled ensembles (docs/theory.md §4). Not a policy by itself: see
// constant_stress.hpp, per_component_stress.hpp and pressure_shear_rate.hpp.
//
//   dP_g/dt = V (sigma_int - sigma_ext) + (1/(3N)) sum_i m_i |v'_i|^2 I     (masked, upper
//   triangle) L = P_g / W_g,   sigma_ext = p_ext I - tau_ext (e_x e_y^T + e_y e_x^T)   (compressive
//   positive)
// so tau_ext > 0 drives L_xy = dv_x/dy > 0. The reference cell is the current cell at every step,
// which turns the paper's -H Sigma H^T into the V (sigma_int - sigma_ext) above.
// Cell mass W_g = N kn a^2 / w_g^2 with w_g = 2.2 sqrt(kn/m) by default (W_g = 0.207 N m a^2).
// Protocol: uses_stress = true, so the step keeps sigma_int and kinetic2 current for both half
// kicks; each half kick advances P_g by dt/2 and sets L = P_g / W_g; the work of the applied shear
// stress is added at the first phase only (once per step, with the mid-step volume).
#pragma once

#include "gdem/ensemble/concepts.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

namespace gdem {

/// Applied stress and cell inertia of a stress-controlled ensemble.
template <scalar T>
struct stress_control {
  T pressure = T(1e-4);  ///< p_ext [kn/a]
  T shear_stress = T(0); ///< tau_ext [kn/a], tension positive; drives L_xy > 0
  T cell_mass = T(0);    ///< W_g [m a^2]; 0 = the default N kn a^2 / w_g^2 (set by `for_particles`)
  T shear_rate = T(0);   ///< imposed L_xy = dv_x/dy [1/time] (pressure_shear_rate only)
};

/// W_g = N kn a^2 / w_g^2 with w_g = w_factor sqrt(kn/m) (docs/theory.md §4).
template <scalar T>
T default_cell_mass(std::size_t n, T kn = T(1), T a = T(1), T m = T(1), T w_factor = T(2.2)) {
  const T wg = w_factor * std::sqrt(kn / m);
  return T(n) * kn * a * a / (wg * wg);
}

/// The default cell mass for these particles: W_g = N kn a^2 / w_g^2 with w_g = w_factor
/// sqrt(kn/m), m the mean particle mass and a the mean diameter. The stiffness cancels
/// (W_g = N m a^2 / w_factor^2), so the same W_g serves every contact law; 0.207 N m a^2 with the
/// default w_factor (docs/theory.md §4).
template <scalar T>
T default_cell_mass(const particles<T>& p, T w_factor = T(2.2)) {
  T m = 0, a = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    m += p.mass[i];
    a += T(2) * p.radius[i];
  }
  const T n = T(p.size());
  m /= n;
  a /= n;
  return n * m * a * a / (w_factor * w_factor);
}

namespace detail {

enum class diagonal_rule { coupled, per_component };

template <scalar T, diagonal_rule Diag, bool ImposedShearRate>
class barostat {
public:
  using scalar_type = T;
  static constexpr bool uses_stress = true;

  barostat() = default;
  explicit barostat(const stress_control<T>& c) : c_(c) { validate(); }

  void validate() const {
    detail::require(c_.pressure > T(0) && std::isfinite(c_.pressure), "ensemble.pressure",
                    "must be > 0 (units kn/a)");
    detail::require(std::isfinite(c_.shear_stress), "ensemble.shear_stress", "must be finite");
    detail::require(c_.cell_mass >= T(0) && std::isfinite(c_.cell_mass), "ensemble.cell_mass",
                    "must be >= 0 (0 selects the default N kn a^2 / w_g^2)");
    detail::require(std::isfinite(c_.shear_rate), "ensemble.shear_rate", "must be finite");
  }

  /// Set the default cell mass for these particles (their mean mass and diameter) if none was
  /// given; the simulation calls it at construction (sized_by_particles).
  void for_particles(const particles<T>& p) {
    if (c_.cell_mass == T(0))
      c_.cell_mass = default_cell_mass<T>(p);
  }

  /// Set the default cell mass for n particles of diameter a and mass m if none was given.
  void for_particles(std::size_t n, T kn = T(1), T a = T(1), T m = T(1)) {
    if (c_.cell_mass == T(0))
      c_.cell_mass = default_cell_mass<T>(n, kn, a, m);
  }

  void half_kick(const ensemble_context<T>& ctx) {
    if (c_.cell_mass == T(0))
      for_particles(ctx.n);
    const T vol = ctx.cell.volume();
    const mat3<T> g = vol * (ctx.sigma_int - external_stress());
    const T mtk = ctx.kinetic2 / T(3 * ctx.n);
    const T h = ctx.dt_half;
    if constexpr (Diag == diagonal_rule::coupled) {
      const T gi = g.trace() / T(3) + mtk;
      for (int k = 0; k < 3; ++k)
        pg_(k, k) += h * gi;
    } else {
      for (int k = 0; k < 3; ++k)
        pg_(k, k) += h * (g(k, k) + mtk);
    }
    if constexpr (!ImposedShearRate)
      pg_(0, 1) += h * g(0, 1);
    pg_(0, 2) += h * g(0, 2);
    pg_(1, 2) += h * g(1, 2);
    update_l();
    // Work of the applied shear stress, dW/dt = V tau_ext (L_xy + L_yx) (docs/theory.md §4),
    // accumulated once per step with the L and mid-step volume that the cell drift uses, so that
    // E_ext - W is conserved to the integrator's order.
    if (ctx.phase == kick_phase::first)
      work_ += T(2) * h * vol * std::exp(l_.trace() * h) * c_.shear_stress * (l_(0, 1) + l_(1, 0));
  }

  [[nodiscard]] mat3<T> velocity_gradient() const noexcept { return l_; }
  [[nodiscard]] bool mtk() const noexcept { return true; }

  /// tr(P_g^T P_g) / (2 W_g) + p_ext V.
  [[nodiscard]] T cell_energy(const triclinic_cell<T>& c) const {
    const T w = c_.cell_mass > T(0) ? c_.cell_mass : T(1);
    T ke = pg_.squaredNorm() / (T(2) * w);
    return ke + c_.pressure * c.volume();
  }

  /// sigma_ext = p_ext I - tau_ext (e_x e_y^T + e_y e_x^T).
  [[nodiscard]] mat3<T> external_stress() const {
    mat3<T> s = c_.pressure * mat3<T>::Identity();
    s(0, 1) = s(1, 0) = -c_.shear_stress;
    return s;
  }

  [[nodiscard]] const stress_control<T>& control() const noexcept { return c_; }
  /// Change the applied stress (e.g. switch tau_ext on after compression); momentum is kept.
  void set_applied(T pressure, T shear_stress) {
    c_.pressure = pressure;
    c_.shear_stress = shear_stress;
    validate();
  }
  /// Change the imposed L_xy (pressure_shear_rate only).
  void set_shear_rate(T rate) {
    detail::require(std::isfinite(rate), "ensemble.shear_rate", "must be finite");
    c_.shear_rate = rate;
    update_l();
  }
  [[nodiscard]] T cell_mass() const noexcept { return c_.cell_mass; }
  [[nodiscard]] const mat3<T>& cell_momentum() const noexcept { return pg_; }
  /// Set P_g (e.g. from a checkpoint). Only what this ensemble can evolve is kept: the upper
  /// triangle; for the coupled rule (constant_stress) the diagonal's mean on all three
  /// diagonal components, which that rule keeps equal; for an imposed shear rate no P_xy (L_xy
  /// is imposed). A momentum written by another ensemble thus becomes one this ensemble
  /// conserves. The momentum, not the cell velocity L = P_g / W_g, is kept.
  void set_cell_momentum(const mat3<T>& p) {
    detail::require(c_.cell_mass > T(0), "ensemble.cell_mass",
                    "set the cell mass (or call for_particles) before the cell momentum");
    detail::require(p.allFinite(), "ensemble.cell_momentum", "must be finite");
    pg_ = p.template triangularView<Eigen::Upper>();
    if constexpr (Diag == diagonal_rule::coupled)
      pg_.diagonal().setConstant(pg_.trace() / T(3));
    if constexpr (ImposedShearRate)
      pg_(0, 1) = T(0);
    update_l();
  }
  /// Accumulated work of the applied shear stress (for the extended-energy balance).
  [[nodiscard]] T shear_work() const noexcept { return work_; }
  /// The exact dynamic state (restartable_ensemble): P_g (column-major), the shear work and
  /// W_g (a default cell mass summed over particles in another order could differ in its last
  /// bit).
  [[nodiscard]] std::vector<T> continuation_state() const {
    std::vector<T> v(pg_.data(), pg_.data() + 9);
    v.push_back(work_);
    v.push_back(c_.cell_mass);
    return v;
  }
  void set_continuation_state(const std::vector<T>& v) {
    detail::require(v.size() == 11 && v[10] > T(0), "ensemble.continuation",
                    "expected P_g, the shear work and a cell mass > 0");
    std::copy(v.begin(), v.begin() + 9, pg_.data());
    work_ = v[9];
    c_.cell_mass = v[10];
    update_l();
  }

private:
  void update_l() {
    const T w = c_.cell_mass > T(0) ? c_.cell_mass : T(1);
    l_ = pg_ / w;
    if constexpr (ImposedShearRate)
      l_(0, 1) = c_.shear_rate;
  }

  stress_control<T> c_{};
  mat3<T> pg_ = mat3<T>::Zero();
  mat3<T> l_ = mat3<T>::Zero();
  T work_ = T(0);
};

} // namespace detail
} // namespace gdem
