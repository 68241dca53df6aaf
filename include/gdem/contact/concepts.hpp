// gdem/contact/concepts.hpp — what a contact law must provide (the ContactLaw concept).
//
// A contact law is a small value type evaluated once per touching pair per step. The fused force
// loop (gdem/core/simulation.hpp) computes the pair geometry and kinematics, calls `evaluate`, and
// accumulates force, torques and the contact virial. `contact/hooke.hpp` is the commented
// prototype; read it first.
//
// Static capabilities let the kernel skip what a law does not need:
//   has_history  — the law keeps per-contact state (history_type), stored beside the pair list and
//                  remapped by particle id at neighbour rebuilds;
//   needs_spin   — the law reads angular velocities and produces torques.
#pragma once

#include "gdem/core/types.hpp"

#include <concepts>

namespace gdem {

/// Pair geometry and kinematics handed to a contact law (THEORY.md section 2).
template <scalar T>
struct contact_geometry {
  vec3<T> n;      ///< unit normal r_ij / |r_ij|, pointing from j to i
  T dist;         ///< |r_ij|
  T delta;        ///< overlap (R_i + R_j) - |r_ij| > 0
  T ri, rj;       ///< radii
  T meff;         ///< effective mass m_i m_j / (m_i + m_j)
  vec3<T> vij;    ///< relative velocity v'_i - v'_j + L r_ij (affine term included)
  vec3<T> wi, wj; ///< angular velocities (unused when !needs_spin)
};

/// What a law returns: the force on i (the force on j is its negative) and the torques.
template <scalar T>
struct contact_result {
  vec3<T> force_i;  ///< total contact force on i from j
  vec3<T> torque_i; ///< torque on i
  vec3<T> torque_j; ///< torque on j
  T normal_force;   ///< signed total normal force F_n (damping included; > 0 is repulsive)
};

/// Empty per-contact state for laws without history.
struct no_history {
  friend constexpr bool operator==(no_history, no_history) noexcept { return true; }
};

template <class C>
concept contact_law = requires(const C& law, const contact_geometry<typename C::scalar_type>& g,
                               typename C::history_type& h, typename C::scalar_type dt) {
  typename C::scalar_type;
  typename C::history_type;
  { C::has_history } -> std::convertible_to<bool>;
  { C::needs_spin } -> std::convertible_to<bool>;
  { law.evaluate(g, h, dt) } -> std::same_as<contact_result<typename C::scalar_type>>;
  { law.energy(g, h) } -> std::convertible_to<typename C::scalar_type>;
  { C::is_active(h) } -> std::convertible_to<bool>;
  { C::reversed(h) } -> std::same_as<typename C::history_type>;
  {
    law.max_frequency(typename C::scalar_type{}, typename C::scalar_type{})
    } -> std::convertible_to<typename C::scalar_type>;
};

/// Lever arms of the tangential force (THEORY.md section 2).
enum class lever_arm {
  proportional, ///< l_i = |r_ij| R_i/(R_i+R_j): conserves angular momentum exactly (default)
  radius        ///< l_i = R_i, as LAMMPS: angular momentum conserved to O(delta/d)
};

namespace detail {
template <scalar T>
GDEM_ALWAYS_INLINE constexpr void lever_arms(const contact_geometry<T>& g, lever_arm mode, T& li,
                                             T& lj) noexcept {
  if (mode == lever_arm::proportional) {
    const T inv = g.dist / (g.ri + g.rj);
    li = g.ri * inv;
    lj = g.rj * inv;
  } else {
    li = g.ri;
    lj = g.rj;
  }
}
} // namespace detail

} // namespace gdem
