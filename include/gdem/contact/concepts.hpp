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

#include <algorithm>
#include <cmath>
#include <concepts>
#include <limits>

namespace gdem {

/// Pair geometry and kinematics handed to a contact law (THEORY.md section 2).
template <scalar T>
struct contact_geometry {
  vec3<T> n;      ///< unit normal r_ij / |r_ij|, pointing from j to i
  T dist;         ///< |r_ij|
  T delta;        ///< overlap (R_i + R_j) - |r_ij| > 0
  T ri, rj;       ///< radii
  T inv_rsum;     ///< 1/(R_i + R_j) (the force loop gets it from a division it shares)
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
    const T inv = g.dist * g.inv_rsum;
    li = g.ri * inv;
    lj = g.rj * inv;
  } else {
    li = g.ri;
    lj = g.rj;
  }
}

/// The Cundall–Strack tangential spring shared by hooke and hertz_mindlin (THEORY.md section 2),
/// written out in scalars: Eigen's partial packets for 3-vectors cost about twice the
/// instructions here, and this runs once per contact per step.
///   v_t = v_ij - (v_ij . n) n - (l_i w_i + l_j w_j) x n;  u += v_t dt;  u -= (u . n) n;
///   f_t = -kt u - damp_t v_t;  if |f_t| > cap: f_t <- cap f_t/|f_t|, u = -(f_t + damp_t v_t)/kt
/// (`inv_kt` = 1/kt, or 0 when kt = 0, which then leaves u = 0 when sliding).
/// On return ft holds f_t and nxft = n x f_t.
template <scalar T>
GDEM_ALWAYS_INLINE void cundall_strack(const contact_geometry<T>& g, T vn, T li, T lj,
                                       vec3<T>& u, T dt, T kt, T inv_kt, T damp_t, T cap,
                                       T (&ft)[3], T (&nxft)[3]) noexcept {
  const T nx = g.n[0], ny = g.n[1], nz = g.n[2];
  const T wx = li * g.wi[0] + lj * g.wj[0], wy = li * g.wi[1] + lj * g.wj[1],
          wz = li * g.wi[2] + lj * g.wj[2];
  const T vtx = g.vij[0] - vn * nx - (wy * nz - wz * ny);
  const T vty = g.vij[1] - vn * ny - (wz * nx - wx * nz);
  const T vtz = g.vij[2] - vn * nz - (wx * ny - wy * nx);
  T ux = u[0] + vtx * dt, uy = u[1] + vty * dt, uz = u[2] + vtz * dt;
  const T un = ux * nx + uy * ny + uz * nz;
  ux -= un * nx;
  uy -= un * ny;
  uz -= un * nz;
  T fx = -kt * ux - damp_t * vtx, fy = -kt * uy - damp_t * vty, fz = -kt * uz - damp_t * vtz;
  const T ft2 = fx * fx + fy * fy + fz * fz;
  if (ft2 > cap * cap) { // sliding (ft2 > 0 here)
    const T scale = cap / std::sqrt(ft2);
    fx *= scale;
    fy *= scale;
    fz *= scale;
    ux = -(fx + damp_t * vtx) * inv_kt;
    uy = -(fy + damp_t * vty) * inv_kt;
    uz = -(fz + damp_t * vtz) * inv_kt;
  }
  u[0] = ux;
  u[1] = uy;
  u[2] = uz;
  ft[0] = fx;
  ft[1] = fy;
  ft[2] = fz;
  nxft[0] = ny * fz - nz * fy;
  nxft[1] = nz * fx - nx * fz;
  nxft[2] = nx * fy - ny * fx;
}

} // namespace detail

} // namespace gdem
