// gdem/ensemble/fixed_cell.hpp — the cell does not move (NVE; docs/theory.md §4 table).
//
// L = 0: particles follow plain velocity Verlet with rotations. For tests and preparation.
// Protocol: uses_stress = false (the stress is computed on demand only); half_kick does nothing.
#pragma once

#include "gdem/ensemble/concepts.hpp"

namespace gdem {

template <scalar T = double>
struct fixed_cell {
  using scalar_type = T;
  static constexpr const char* name = "fixed_cell";
  static constexpr bool uses_stress = false; ///< the stress is computed on demand only
  void half_kick(const ensemble_context<T>&) noexcept {}
  [[nodiscard]] mat3<T> velocity_gradient() const noexcept { return mat3<T>::Zero(); }
  [[nodiscard]] bool mtk() const noexcept { return false; }
  [[nodiscard]] T cell_energy(const triclinic_cell<T>&) const noexcept { return T(0); }
};

static_assert(ensemble<fixed_cell<double>> && !stress_driven<fixed_cell<double>> &&
              !has_cell_momentum<fixed_cell<double>>);

} // namespace gdem
