// gdem/ensemble/constant_stress.hpp — the paper's stress-controlled cell (docs/theory.md §4).
//
// Parrinello–Rahman cell momentum with the MTK pair of terms. The three diagonal components are
// driven by the same V (p_int - p_ext) (+ MTK) and stay equal (isotropic dilation,
// F_xx = F_yy = F_zz; LAMMPS "couple xyz"); xy by V (sigma_xy + tau_ext), xz and yz by V sigma_xz,
// V sigma_yz. In steady flow <sigma_xy> = -tau_ext, <sigma_xz> = <sigma_yz> = 0, <p> = p_ext.
// Parameters: stress_control (p_ext, tau_ext [kn/a], W_g [m a^2]).
// Conserved (no damping, no friction): E_ext = E_kin + E_pot + tr(P_g^T P_g)/(2 W_g) + p_ext V at
// tau_ext = 0; at tau_ext != 0, E_ext minus shear_work().
#pragma once

#include "gdem/ensemble/detail_barostat.hpp"

namespace gdem {

template <scalar T = double>
class constant_stress : public detail::barostat<T, detail::diagonal_rule::coupled, false> {
  using base = detail::barostat<T, detail::diagonal_rule::coupled, false>;

public:
  static constexpr const char* name = "constant_stress";
  using base::base;
};

static_assert(stress_driven<constant_stress<double>> &&
              has_cell_momentum<constant_stress<double>> &&
              sized_by_particles<constant_stress<double>>);

} // namespace gdem
