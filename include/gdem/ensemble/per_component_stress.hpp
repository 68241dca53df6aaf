// gdem/ensemble/per_component_stress.hpp — each diagonal stress component balanced on its own
// (the paper's eq. 2.10d as printed; docs/theory.md §4).
//
// dP_ii/dt = V (sigma_ii - p_ext) + MTK; off-diagonal as constant_stress. Because the flow's
// N0 = (2 s_zz - s_xx - s_yy)/2 < 0, the vorticity direction collapses: the simulation stops with
// a simulation_error diagnosis when the smallest perpendicular width falls below 2 (cutoff + skin).
#pragma once

#include "gdem/ensemble/detail_barostat.hpp"

namespace gdem {

template <scalar T = double>
class per_component_stress
    : public detail::barostat<T, detail::diagonal_rule::per_component, false> {
  using base = detail::barostat<T, detail::diagonal_rule::per_component, false>;

public:
  static constexpr const char* name = "per_component_stress";
  using base::base;
};

static_assert(stress_driven<per_component_stress<double>> &&
              has_cell_momentum<per_component_stress<double>> &&
              sized_by_particles<per_component_stress<double>>);

} // namespace gdem
