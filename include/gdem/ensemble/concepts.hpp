// gdem/ensemble/concepts.hpp — the Ensemble concept: a rule for how the cell moves.
//
// The integrator (gdem/integrate/simulation.hpp; docs/theory.md §4, "Integrator") calls
//   half_kick(ctx)          twice per step: ctx.phase = first at the start of the step, second
//                           at its end, with the internal stress of the current state (stress
//                           ensembles advance the cell momentum P_g by dt/2; prescribed-rate
//                           ensembles do nothing);
//   act_on_particles(ctx, p) only for an ensemble that has it (acts_on_particles): after the
//                           first half kick and after the end-of-step particle kick (before the
//                           stress), with the same phases; it may change the peculiar velocities
//                           p.v and spins p.w (a drag, a thermostat), nothing else;
//   velocity_gradient()     L used for the -L p terms, the drift H <- exp(L dt) H and the affine
//                           term L r_ij of the contact relative velocity;
//   mtk()                   whether the MTK pair of terms is active (particles: -(tr L / 3N) p);
//   cell_energy(cell)       the cell's contribution to the extended energy
//                           (tr(P_g^T P_g) / (2 W_g) + p_ext V; zero for prescribed cells).
// The simulation itself checks, before committing a step, that the new cell keeps the width
// condition and that L is finite (simulation_error otherwise).
#pragma once

#include "gdem/core/cell.hpp"
#include "gdem/core/particles.hpp"

#include <concepts>
#include <vector>

namespace gdem {

/// Which of the step's two half kicks is being applied.
enum class kick_phase { first, second };

/// What an ensemble may read at a half kick.
template <scalar T>
struct ensemble_context {
  const triclinic_cell<T>& cell;
  const mat3<T>& sigma_int;             ///< internal stress (compressive positive, symmetrised)
  T kinetic2;                           ///< sum_i m_i |v'_i|^2 (twice the peculiar kinetic energy)
  std::size_t n;                        ///< number of particles
  T dt_half;                            ///< dt / 2
  kick_phase phase = kick_phase::first; ///< the step's first or second half kick
};

template <class E>
concept ensemble = requires(E e, const E& ce, const ensemble_context<typename E::scalar_type>& ctx,
                            const triclinic_cell<typename E::scalar_type>& c) {
  typename E::scalar_type;
  { E::uses_stress } -> std::convertible_to<bool>;
  {e.half_kick(ctx)};
  { ce.velocity_gradient() } -> std::convertible_to<mat3<typename E::scalar_type>>;
  { ce.mtk() } -> std::convertible_to<bool>;
  { ce.cell_energy(c) } -> std::convertible_to<typename E::scalar_type>;
};

/// An ensemble whose half kicks read the internal stress and the kinetic energy (the barostats:
/// `uses_stress = true`): the simulation sums them at every half step. For the others
/// (`uses_stress = false`) the stress is computed on demand and ctx.sigma_int is not current.
template <class E>
concept stress_driven = ensemble<E> && E::uses_stress;

/// An ensemble that acts on the particles' momenta (see the protocol above).
template <class E>
concept acts_on_particles = ensemble<E> &&
    requires(E e, const ensemble_context<typename E::scalar_type>& ctx,
             particles<typename E::scalar_type>& p) {
  e.act_on_particles(ctx, p);
};

/// An ensemble whose defaults depend on the particles (a stress ensemble's default cell mass
/// W_g): the simulation calls `for_particles(p)` once, at construction.
template <class E>
concept sized_by_particles = ensemble<E> &&
    requires(E e, const particles<typename E::scalar_type>& p) {
  e.for_particles(p);
};

/// An ensemble with a cell momentum P_g that a checkpoint keeps and restores.
template <class E>
concept has_cell_momentum = ensemble<E> &&
    requires(E e, const E& ce, const mat3<typename E::scalar_type>& g) {
  { ce.cell_momentum() } -> std::convertible_to<mat3<typename E::scalar_type>>;
  e.set_cell_momentum(g);
};

/// An ensemble whose dynamic state (beyond its configuration) a checkpoint keeps exactly:
/// continuation_state() lists it as reals, set_continuation_state(v) restores it bit for bit
/// (parameter_error "ensemble.continuation" for a list of another length). An ensemble without
/// it is taken to have none beyond its cell momentum (has_cell_momentum).
template <class E>
concept restartable_ensemble = ensemble<E> &&
    requires(const E& ce, E e, const std::vector<typename E::scalar_type>& v) {
  { ce.continuation_state() } -> std::same_as<std::vector<typename E::scalar_type>>;
  e.set_continuation_state(v);
};

} // namespace gdem
