// gdem/ensemble/constant_volume.hpp — imposed velocity gradient (docs/theory.md §4 table).
//
// L is prescribed and upper triangular; H <- exp(L dt) H, particles follow the SLLOD equations
// (dp/dt = f - L p, no MTK), with no walls: a contact across the periodic boundary sees the
// Lees–Edwards velocity through the affine term L r_ij. `constant_volume` requires tr L = 0
// (simple shear: L = shear_rate e_x e_y^T, the same quantity as LAMMPS fix deform xy erate);
// `imposed_rate` accepts any upper-triangular L (e.g. isotropic compression for preparation).
// Protocol: uses_stress = false (the stress is computed on demand only); half_kick does nothing.
#pragma once

#include "gdem/ensemble/concepts.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace gdem {

template <scalar T = double>
class imposed_rate {
public:
  using scalar_type = T;
  static constexpr const char* name = "imposed_rate";
  static constexpr bool uses_stress = false; ///< the stress is computed on demand only

  imposed_rate() = default;
  explicit imposed_rate(const mat3<T>& l) { set_velocity_gradient(l); }

  void set_velocity_gradient(const mat3<T>& l) {
    detail::require(l.allFinite(), "ensemble.velocity_gradient", "must be finite");
    detail::require(l(1, 0) == T(0) && l(2, 0) == T(0) && l(2, 1) == T(0),
                    "ensemble.velocity_gradient",
                    "must be upper triangular (L_yx = L_zx = L_zy = 0)");
    l_ = l;
  }
  void half_kick(const ensemble_context<T>&) noexcept {}
  [[nodiscard]] mat3<T> velocity_gradient() const noexcept { return l_; }
  [[nodiscard]] bool mtk() const noexcept { return false; }
  [[nodiscard]] T cell_energy(const triclinic_cell<T>&) const noexcept { return T(0); }
  /// The exact dynamic state (restartable_ensemble): L, column-major.
  [[nodiscard]] std::vector<T> continuation_state() const {
    return std::vector<T>(l_.data(), l_.data() + 9);
  }
  void set_continuation_state(const std::vector<T>& v) {
    detail::require(v.size() == 9, "ensemble.continuation", "expected the 9 components of L");
    std::copy(v.begin(), v.end(), l_.data());
  }

private:
  mat3<T> l_ = mat3<T>::Zero();
};

template <scalar T = double>
class constant_volume : public imposed_rate<T> {
public:
  static constexpr const char* name = "constant_volume";
  constant_volume() = default;
  /// Simple shear along x with gradient along y: L = shear_rate e_x e_y^T.
  explicit constant_volume(T shear_rate) { set_shear_rate(shear_rate); }
  explicit constant_volume(const mat3<T>& l) { set_velocity_gradient(l); }

  void set_shear_rate(T rate) {
    detail::require(std::isfinite(rate), "ensemble.shear_rate", "must be finite");
    mat3<T> l = mat3<T>::Zero();
    l(0, 1) = rate;
    imposed_rate<T>::set_velocity_gradient(l);
  }
  void set_velocity_gradient(const mat3<T>& l) {
    detail::require(std::abs(l.trace()) <= T(1e-12) * (T(1) + l.cwiseAbs().maxCoeff()),
                    "ensemble.velocity_gradient", "constant volume needs tr L = 0");
    imposed_rate<T>::set_velocity_gradient(l);
  }
};

static_assert(ensemble<imposed_rate<double>> && !stress_driven<imposed_rate<double>>);
static_assert(ensemble<constant_volume<double>> && !stress_driven<constant_volume<double>> &&
              !has_cell_momentum<constant_volume<double>>);

} // namespace gdem
