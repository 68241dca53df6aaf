// gdem/ensemble/pressure_shear_rate.hpp — pressure-controlled diagonal with an imposed shear rate
// (docs/theory.md §4 table, "mixed").
//
// Diagonal as constant_stress (isotropic dilation driven by V (p_int - p_ext) + MTK); L_xy =
// shear_rate prescribed; xz and yz free as in constant_stress. Parameters: stress_control
// (p_ext, W_g, shear_rate = dv_x/dy [1/time]; tau_ext is ignored and must be 0).
#pragma once

#include "gdem/ensemble/detail_barostat.hpp"

namespace gdem {

template <scalar T = double>
class pressure_shear_rate : public detail::barostat<T, detail::diagonal_rule::coupled, true> {
  using base = detail::barostat<T, detail::diagonal_rule::coupled, true>;

public:
  static constexpr const char* name = "pressure_shear_rate";
  pressure_shear_rate() = default;
  explicit pressure_shear_rate(const stress_control<T>& c) : base(c) {
    detail::require(c.shear_stress == T(0), "ensemble.shear_stress_ratio",
                    "must be 0 for pressure_shear_rate (the shear rate is imposed)");
  }
  /// Change the applied pressure; the shear stress must stay 0 (the shear rate is imposed).
  void set_applied(T pressure, T shear_stress) {
    detail::require(shear_stress == T(0), "ensemble.shear_stress_ratio",
                    "must be 0 for pressure_shear_rate (the shear rate is imposed)");
    base::set_applied(pressure, shear_stress);
  }
};

static_assert(stress_driven<pressure_shear_rate<double>> &&
              has_cell_momentum<pressure_shear_rate<double>> &&
              sized_by_particles<pressure_shear_rate<double>>);

} // namespace gdem
