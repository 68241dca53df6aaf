// viscous_drag.hpp — an ensemble written outside the library that acts on particle momenta: a
// viscous drag on the peculiar velocities, dv'/dt = -v'/tau, on top of any ensemble that moves
// the cell (the wrapped ensemble `Cell`).
//
// The simulation calls act_on_particles(ctx, p) twice per step (ctx.phase = first after the
// first half kick, second after the end-of-step particle kick), each time with ctx.dt_half = dt/2;
// the drag applies the exact decay v' <- exp(-dt/(2 tau)) v' for the half step, so that without
// forces the kinetic energy decays as exp(-2 t / tau).
#pragma once

#include <gdem/ensemble/concepts.hpp>

#include <cmath>
#include <utility>

template <gdem::ensemble Cell>
class viscous_drag {
public:
  using scalar_type = typename Cell::scalar_type;
  using T = scalar_type;
  static constexpr bool uses_stress = Cell::uses_stress;

  viscous_drag(Cell cell, T tau) : cell_(std::move(cell)), tau_(tau) {}

  /// The drag on the particles: v' <- exp(-dt/(2 tau)) v' at each half step.
  void act_on_particles(const gdem::ensemble_context<T>& ctx, gdem::particles<T>& p) const {
    const T decay = std::exp(-ctx.dt_half / tau_);
    for (auto& v : p.v)
      v *= decay;
  }

  // The cell's motion is the wrapped ensemble's.
  void half_kick(const gdem::ensemble_context<T>& ctx) { cell_.half_kick(ctx); }
  [[nodiscard]] gdem::mat3<T> velocity_gradient() const { return cell_.velocity_gradient(); }
  [[nodiscard]] bool mtk() const { return cell_.mtk(); }
  [[nodiscard]] T cell_energy(const gdem::triclinic_cell<T>& c) const {
    return cell_.cell_energy(c);
  }
  [[nodiscard]] T tau() const noexcept { return tau_; }

private:
  Cell cell_;
  T tau_;
};
