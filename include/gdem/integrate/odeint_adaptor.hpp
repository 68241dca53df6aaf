// gdem/integrate/odeint_adaptor.hpp — let a Boost.odeint stepper drive a gdem system.
//
// The same force kernel as the production step, exposed as a first-order system
//   x = [ r (3N) | v (3N) | w (3N) ],  dr/dt = v,  dv/dt = f/m,  dw/dt = torque/I
// for a fixed cell (L = 0). Tangential spring histories are not part of the ODE state: they are
// frozen (the kernel is called with history_dt = 0), so the adaptor is exact for laws without
// history and for contacts whose tangential spring stays zero (head-on collisions). It is the
// reference used by the convergence tests (e.g. against runge_kutta_dopri5).
#pragma once

#include "gdem/ensemble/fixed_cell.hpp"
#include "gdem/integrate/simulation.hpp"

#include <vector>

namespace gdem {

template <class Sim>
class odeint_system {
public:
  using T = typename Sim::scalar_type;
  using state_type = std::vector<T>;
  static_assert(std::same_as<typename Sim::ensemble_type, fixed_cell<T>>,
                "odeint_system drives a fixed cell only (positions are r = H s with H constant)");

  explicit odeint_system(Sim& sim) : sim_(&sim) {}

  /// Current state of the simulation as an odeint state vector (real positions).
  [[nodiscard]] state_type pack() const {
    const auto& p = sim_->state();
    const std::size_t n = p.size();
    state_type x(9 * n);
    for (std::size_t i = 0; i < n; ++i) {
      const vec3<T> r = sim_->cell().to_real(p.s[i]);
      for (int k = 0; k < 3; ++k) {
        x[3 * i + k] = r[k];
        x[3 * n + 3 * i + k] = p.v[i][k];
        x[6 * n + 3 * i + k] = p.w[i][k];
      }
    }
    return x;
  }

  /// Load an odeint state vector into the simulation (positions are wrapped into the cell).
  void unpack(const state_type& x) {
    auto& p = sim_->state();
    const std::size_t n = p.size();
    for (std::size_t i = 0; i < n; ++i) {
      vec3<T> r, v, w;
      for (int k = 0; k < 3; ++k) {
        r[k] = x[3 * i + k];
        v[k] = x[3 * n + 3 * i + k];
        w[k] = x[6 * n + 3 * i + k];
      }
      p.s[i] = triclinic_cell<T>::wrap(sim_->cell().to_reduced(r));
      p.v[i] = v;
      p.w[i] = w;
    }
  }

  void operator()(const state_type& x, state_type& dxdt, T /*t*/) {
    unpack(x);
    sim_->compute_forces(T(0));
    const auto& p = sim_->state();
    const std::size_t n = p.size();
    dxdt.resize(x.size());
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) {
        dxdt[3 * i + k] = x[3 * n + 3 * i + k];
        dxdt[3 * n + 3 * i + k] = p.f[i][k] * p.inv_mass[i];
        dxdt[6 * n + 3 * i + k] = p.torque[i][k] * p.inv_inertia[i];
      }
  }

private:
  Sim* sim_;
};

} // namespace gdem
