// gdem/contact/concepts.hpp — what a contact law must provide (the ContactLaw concept).
//
// A contact law is a small value type evaluated once per touching pair per step. The fused force
// pass (gdem/integrate/detail/force_kernel.hpp) computes the pair geometry and kinematics, calls
// `evaluate`, and accumulates force, torques and the contact virial. `contact/hooke.hpp` is the
// commented prototype; read it first.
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

/// Pair geometry and kinematics handed to a contact law (docs/theory.md §2).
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

/// One contact in scalars: the lane of a structure-of-arrays batch (the force loop evaluates
/// contacts in batches so that the arithmetic vectorises across contacts). Inputs as in
/// contact_geometry (n = (nx, ny, nz), v_ij = (vx, vy, vz), w_i, w_j), the 3-vector history
/// (ux, uy, uz) in and out (unused by laws without history), and the results: force on i
/// (fx, fy, fz), torques on i and j, signed normal force fn.
template <scalar T>
struct contact_lane {
  T nx, ny, nz, dist, delta, ri, rj, inv_rsum, meff;
  T vx, vy, vz, wix, wiy, wiz, wjx, wjy, wjz;
  T ux, uy, uz;
  T fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz, fn;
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

/// A contact law the force loop can evaluate in vectorised batches: it provides
/// `evaluate_lane(contact_lane<T>&, T dt) const` (scalar code without branches on the contact
/// state, inlined into a loop over lanes), and its history is a 3-vector or nothing. Its
/// evaluate() must be the same computation (detail::evaluate_one does that). Other laws are
/// evaluated one contact at a time.
template <class C>
concept lane_contact_law = contact_law<C> &&
    (std::same_as<typename C::history_type, vec3<typename C::scalar_type>> ||
     std::same_as<typename C::history_type,
                  no_history>)&&requires(const C& law, contact_lane<typename C::scalar_type>& c,
                                         typename C::scalar_type dt) {
  { law.evaluate_lane(c, dt) } -> std::same_as<void>;
};

/// Lever arms of the tangential force (docs/theory.md §2).
enum class lever_arm {
  proportional, ///< l_i = |r_ij| R_i/(R_i+R_j): conserves angular momentum exactly (default)
  radius        ///< l_i = R_i, as LAMMPS: angular momentum conserved to O(delta/d)
};

/// The interaction rule the force pass follows for a law: a pair interacts while
///   |r_ij| < R_i + R_j + law.reach_beyond_contact()
/// (the law's pull-off distance, >= 0; 0 for a law without that member: hard spheres, which
/// interact only while they overlap), and the neighbour cutoff grows by the same distance. When
/// a pair stops interacting its history is reset, unless the law declares
/// `static constexpr bool resets_history = false`. Contact counts, Z and rattlers count the
/// interacting pairs.
template <class C>
concept reaches_beyond_contact = contact_law<C> && requires(const C& law) {
  { law.reach_beyond_contact() } -> std::convertible_to<typename C::scalar_type>;
};

/// The distance beyond contact within which a pair interacts under `law` (0 for hard spheres).
template <contact_law Law>
[[nodiscard]] typename Law::scalar_type reach_beyond_contact(const Law& law) {
  if constexpr (reaches_beyond_contact<Law>)
    return law.reach_beyond_contact();
  else
    return typename Law::scalar_type(0);
}

/// Whether the history of a pair is reset when it stops interacting (true unless the law
/// declares `resets_history = false`).
template <contact_law Law>
inline constexpr bool history_resets = [] {
  if constexpr (requires { Law::resets_history; })
    return bool(Law::resets_history);
  else
    return true;
}();

/// The Cundall–Strack tangential spring shared by hooke and hertz_mindlin (docs/theory.md §2),
/// on one lane, in scalars (a building block for laws with a tangential spring):
///   v_t = v_ij - (v_ij . n) n - (l_i w_i + l_j w_j) x n;  u += v_t dt;  u -= (u . n) n;
///   f_t = -kt u - damp_t v_t;  if |f_t| > cap: f_t <- cap f_t/|f_t|, u = -(f_t + damp_t v_t)/kt
/// (`inv_kt` = 1/kt, or 0 when kt = 0, which then leaves u = 0 when sliding). The sliding test is
/// written as selects, which the compiler turns into blends in a batch loop (with
/// -fno-trapping-math; see docs/contact_laws.md) and into a branch here.
/// Writes the history, the total force on i (F_n n + f_t, with c.fn already set) and the torques -l
/// n x f_t.
template <scalar T>
GDEM_ALWAYS_INLINE void cundall_strack(contact_lane<T>& c, T vn, T li, T lj, T dt, T kt, T inv_kt,
                                       T damp_t, T cap) noexcept {
  const T nx = c.nx, ny = c.ny, nz = c.nz;
  const T wx = li * c.wix + lj * c.wjx, wy = li * c.wiy + lj * c.wjy, wz = li * c.wiz + lj * c.wjz;
  const T vtx = c.vx - vn * nx - (wy * nz - wz * ny);
  const T vty = c.vy - vn * ny - (wz * nx - wx * nz);
  const T vtz = c.vz - vn * nz - (wx * ny - wy * nx);
  T ux = c.ux + vtx * dt, uy = c.uy + vty * dt, uz = c.uz + vtz * dt;
  const T un = ux * nx + uy * ny + uz * nz;
  ux -= un * nx;
  uy -= un * ny;
  uz -= un * nz;
  T fx = -kt * ux - damp_t * vtx, fy = -kt * uy - damp_t * vty, fz = -kt * uz - damp_t * vtz;
  const T ft2 = fx * fx + fy * fy + fz * fz;
  const bool sliding = ft2 > cap * cap; // then ft2 > 0 (+ the smallest normal keeps lanes that
                                        // are not sliding free of 0/0 when computed anyway)
  const T scale = sliding ? cap / std::sqrt(ft2 + std::numeric_limits<T>::min()) : T(1);
  fx *= scale;
  fy *= scale;
  fz *= scale;
  c.ux = sliding ? -(fx + damp_t * vtx) * inv_kt : ux;
  c.uy = sliding ? -(fy + damp_t * vty) * inv_kt : uy;
  c.uz = sliding ? -(fz + damp_t * vtz) * inv_kt : uz;
  const T tx = ny * fz - nz * fy, ty = nz * fx - nx * fz, tz = nx * fy - ny * fx; // n x f_t
  c.fx = c.fn * nx + fx;
  c.fy = c.fn * ny + fy;
  c.fz = c.fn * nz + fz;
  c.tix = -li * tx;
  c.tiy = -li * ty;
  c.tiz = -li * tz;
  c.tjx = -lj * tx;
  c.tjy = -lj * ty;
  c.tjz = -lj * tz;
}

/// Lever arms on a lane (docs/theory.md §2).
template <scalar T>
GDEM_ALWAYS_INLINE void lever_arms(const contact_lane<T>& c, lever_arm mode, T& li,
                                   T& lj) noexcept {
  const T s = mode == lever_arm::proportional ? c.dist * c.inv_rsum : T(1);
  li = c.ri * s;
  lj = c.rj * s;
}

/// A lane from a geometry and a 3-vector history (or none), for the one-contact evaluate().
template <scalar T, class H>
GDEM_ALWAYS_INLINE contact_lane<T> make_lane(const contact_geometry<T>& g, const H& u) noexcept {
  contact_lane<T> c{};
  c.nx = g.n[0];
  c.ny = g.n[1];
  c.nz = g.n[2];
  c.dist = g.dist;
  c.delta = g.delta;
  c.ri = g.ri;
  c.rj = g.rj;
  c.inv_rsum = g.inv_rsum;
  c.meff = g.meff;
  c.vx = g.vij[0];
  c.vy = g.vij[1];
  c.vz = g.vij[2];
  c.wix = g.wi[0];
  c.wiy = g.wi[1];
  c.wiz = g.wi[2];
  c.wjx = g.wj[0];
  c.wjy = g.wj[1];
  c.wjz = g.wj[2];
  if constexpr (std::same_as<H, vec3<T>>) {
    c.ux = u[0];
    c.uy = u[1];
    c.uz = u[2];
  }
  return c;
}

/// The geometry of a lane (for a law evaluated one contact at a time).
template <scalar T>
GDEM_ALWAYS_INLINE contact_geometry<T> geometry_of(const contact_lane<T>& c) noexcept {
  contact_geometry<T> g;
  g.n = vec3<T>(c.nx, c.ny, c.nz);
  g.dist = c.dist;
  g.delta = c.delta;
  g.ri = c.ri;
  g.rj = c.rj;
  g.inv_rsum = c.inv_rsum;
  g.meff = c.meff;
  g.vij = vec3<T>(c.vx, c.vy, c.vz);
  g.wi = vec3<T>(c.wix, c.wiy, c.wiz);
  g.wj = vec3<T>(c.wjx, c.wjy, c.wjz);
  return g;
}

/// Copy a one-contact result into a lane's result fields.
template <scalar T>
GDEM_ALWAYS_INLINE void set_result(contact_lane<T>& c, const contact_result<T>& r) noexcept {
  c.fx = r.force_i[0];
  c.fy = r.force_i[1];
  c.fz = r.force_i[2];
  c.tix = r.torque_i[0];
  c.tiy = r.torque_i[1];
  c.tiz = r.torque_i[2];
  c.tjx = r.torque_j[0];
  c.tjy = r.torque_j[1];
  c.tjz = r.torque_j[2];
  c.fn = r.normal_force;
}

/// evaluate() of a lane law through its evaluate_lane(): one lane from the geometry and the
/// history, the history written back (the one-contact evaluate() of frictionless.hpp and
/// hooke.hpp is this call).
template <class Law, class H>
GDEM_ALWAYS_INLINE contact_result<typename Law::scalar_type>
evaluate_as_lane(const Law& law, const contact_geometry<typename Law::scalar_type>& g, H& u,
                 typename Law::scalar_type dt) noexcept {
  using T = typename Law::scalar_type;
  contact_lane<T> c = make_lane(g, u);
  law.evaluate_lane(c, dt);
  if constexpr (std::same_as<H, vec3<T>>)
    u = vec3<T>(c.ux, c.uy, c.uz);
  return {vec3<T>(c.fx, c.fy, c.fz), vec3<T>(c.tix, c.tiy, c.tiz), vec3<T>(c.tjx, c.tjy, c.tjz),
          c.fn};
}

} // namespace gdem
