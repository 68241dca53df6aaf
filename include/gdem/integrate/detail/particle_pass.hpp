// gdem/integrate/detail/particle_pass.hpp — the per-particle arithmetic of the step
// (docs/theory.md §4) over a particle range [i0, i1): no threads, no policies.
//
//   kick_drift: v' <- S v' + h f/m,  w += h t/I,  s <- wrap(s + H_mid^-1 v' dt); zeroes f (and
//               the torque with spin) for the force pass; returns max |ds|^2;
//   end_kick:   v' <- S (v' + h f/m),  w += h t/I; adds sum m v' (x) v' in index order.
// S = exp(-(L + [MTK] tr L/(3N) I) dt/2) is upper triangular (identity unless the cell moves).
// With `exclusive` (threads share the cache lines written here), the lines are fetched for
// writing ahead of the sweep (PREFETCHW).
#pragma once

#include "gdem/core/cell.hpp"
#include "gdem/core/linalg.hpp"
#include "gdem/core/particles.hpp"
#include "gdem/core/types.hpp"
#include "gdem/detail/hardware.hpp"

#include <algorithm>
#include <cstddef>

namespace gdem::detail {

/// Particles ahead of the sweep for PREFETCHW.
inline constexpr std::size_t write_ahead = 32;

/// PREFETCHW of the lines holding particles [k, k + 8) of an interleaved x, y, z array.
template <class T>
GDEM_ALWAYS_INLINE void prefetchw_group(const T* a, std::size_t k) noexcept {
  for (std::size_t q = 0; q < 24; q += 64 / sizeof(T)) // 24 values; every line's start or end
    prefetchw(a + 3 * k + q);                          // falls in this group or the next
}

/// body(i) for i in [i0, i1) in order; with `exclusive`, in groups of 8 particles, each preceded
/// by ahead(k) for the group write_ahead particles on (only groups inside [i0, i1)). Without it,
/// the plain loop (so that the one-thread path keeps its code).
template <class Ahead, class Body>
GDEM_ALWAYS_INLINE void sweep(std::size_t i0, std::size_t i1, bool exclusive, Ahead&& ahead,
                              Body&& body) {
  if (!exclusive) {
    for (std::size_t i = i0; i < i1; ++i)
      body(i);
    return;
  }
  for (std::size_t g = i0; g < i1; g += 8) {
    if (g + write_ahead + 8 <= i1)
      ahead(g + write_ahead);
    const std::size_t ge = std::min(g + 8, i1);
    for (std::size_t i = g; i < ge; ++i)
      body(i);
  }
}

/// Coefficients of the end-of-step half kick v' <- S (v' + h f/m), w += h t/I.
template <scalar T>
struct kick_coefficients {
  T h;
  bool moving;
  T s00, s01, s02, s11, s12, s22;
};

/// Coefficients of the kick-drift: the kick's S and h, and G = dt H_mid^-1 (upper triangular).
template <scalar T>
struct drift_coefficients {
  kick_coefficients<T> kick;
  T g00, g01, g02, g11, g12, g22;
};

/// The cell's motion over a step (steps 2-3 of the step) and the particle pass's coefficients.
template <scalar T>
struct cell_step {
  bool moving;   ///< L != 0
  mat3<T> h_new; ///< exp(L dt) H (lower triangle zero)
  drift_coefficients<T> drift;
};

/// H_new = exp(L dt) H, S = exp(-(L + [mtk] tr L/(3n) I) dt/2) and G = dt H_mid^-1 with
/// H_mid = exp(L dt/2) H (S = I and H_mid = H when L = 0).
template <scalar T>
cell_step<T> plan_cell_step(const mat3<T>& l, const triclinic_cell<T>& cell, T dt, bool mtk,
                            std::size_t n) {
  const T h = T(0.5) * dt;
  const bool moving = !l.isZero(T(0));
  mat3<T> h_new = cell.h();
  if (moving) {
    h_new = expm<T>(l * dt) * cell.h();
    h_new(1, 0) = h_new(2, 0) = h_new(2, 1) = T(0);
  }
  mat3<T> scale = mat3<T>::Identity();
  if (moving) {
    mat3<T> a = l;
    if (mtk)
      a.diagonal().array() += l.trace() / T(3 * n);
    scale = expm<T>(-a * h);
  }
  const mat3<T> hmid_inv = moving ? mat3<T>((expm<T>(l * h) * cell.h()).inverse()) : cell.h_inv();
  const kick_coefficients<T> kc{h,           moving,      scale(0, 0), scale(0, 1),
                                scale(0, 2), scale(1, 1), scale(1, 2), scale(2, 2)};
  return {moving,
          h_new,
          {kc, dt * hmid_inv(0, 0), dt * hmid_inv(0, 1), dt * hmid_inv(0, 2), dt * hmid_inv(1, 1),
           dt * hmid_inv(1, 2), dt * hmid_inv(2, 2)}};
}

/// The first half kick and the drift of particles [i0, i1); returns the largest |ds|^2 (the
/// reduced step, for the neighbour strategy's rebuild test).
template <bool NeedsSpin, scalar T>
T kick_drift(particles<T>& p, std::size_t i0, std::size_t i1, const drift_coefficients<T>& c,
             bool exclusive) {
  const T h = c.kick.h;
  const bool moving = c.kick.moving;
  const T s00 = c.kick.s00, s01 = c.kick.s01, s02 = c.kick.s02, s11 = c.kick.s11, s12 = c.kick.s12,
          s22 = c.kick.s22;
  const T g00 = c.g00, g01 = c.g01, g02 = c.g02, g11 = c.g11, g12 = c.g12, g22 = c.g22;
  T ds2max = 0;
  T* v = p.v.data()->data();
  T* w = p.w.data()->data();
  T* s = p.s.data()->data();
  T* f = p.f.data()->data();
  T* tq = p.torque.data()->data();
  const auto written_soon = [&](std::size_t k) { // the lines this pass writes
    detail::prefetchw_group(s, k);
    detail::prefetchw_group(v, k);
    if constexpr (NeedsSpin)
      detail::prefetchw_group(w, k);
  };
  detail::sweep(i0, i1, exclusive, written_soon, [&](std::size_t i) GDEM_LAMBDA_INLINE {
    T vx = v[3 * i], vy = v[3 * i + 1], vz = v[3 * i + 2];
    if (moving) { // the thermostat-free scaling exp(-(L + ...) dt/2), upper triangular
      vx = s00 * vx + s01 * vy + s02 * vz;
      vy = s11 * vy + s12 * vz;
      vz = s22 * vz;
    }
    const T hm = h * p.inv_mass[i];
    vx += hm * f[3 * i];
    vy += hm * f[3 * i + 1];
    vz += hm * f[3 * i + 2];
    f[3 * i] = f[3 * i + 1] = f[3 * i + 2] = T(0); // the force pass accumulates into zeros
    v[3 * i] = vx;
    v[3 * i + 1] = vy;
    v[3 * i + 2] = vz;
    T wx = w[3 * i], wy = w[3 * i + 1], wz = w[3 * i + 2];
    if constexpr (NeedsSpin) {
      const T hi = h * p.inv_inertia[i];
      wx += hi * tq[3 * i];
      wy += hi * tq[3 * i + 1];
      wz += hi * tq[3 * i + 2];
      tq[3 * i] = tq[3 * i + 1] = tq[3 * i + 2] = T(0);
      w[3 * i] = wx;
      w[3 * i + 1] = wy;
      w[3 * i + 2] = wz;
    }
    const T dsx = g00 * vx + g01 * vy + g02 * vz, dsy = g11 * vy + g12 * vz, dsz = g22 * vz;
    ds2max = std::max(ds2max, dsx * dsx + dsy * dsy + dsz * dsz);
    const vec3<T> sn =
        triclinic_cell<T>::wrap(vec3<T>(s[3 * i] + dsx, s[3 * i + 1] + dsy, s[3 * i + 2] + dsz));
    s[3 * i] = sn[0];
    s[3 * i + 1] = sn[1];
    s[3 * i + 2] = sn[2];
  });
  return ds2max;
}

/// The end-of-step half kick of particles [i0, i1); with SumKinetic adds sum m v' (x) v' to
/// k[0..5] (xx, xy, xz, yy, yz, zz), one running sum across calls (bitwise the sum of a single
/// pass); k is left unchanged otherwise.
template <bool NeedsSpin, bool SumKinetic, scalar T>
void end_kick(particles<T>& p, std::size_t i0, std::size_t i1, const kick_coefficients<T>& c, T* k,
              bool exclusive) {
  T* v = p.v.data()->data();
  T* w = p.w.data()->data();
  const T* f = p.f.data()->data();
  const T* tq = p.torque.data()->data();
  const T h = c.h;
  T kxx = k[0], kxy = k[1], kxz = k[2], kyy = k[3], kyz = k[4], kzz = k[5];
  const auto written_soon = [&](std::size_t q) {
    detail::prefetchw_group(v, q);
    if constexpr (NeedsSpin)
      detail::prefetchw_group(w, q);
  };
  detail::sweep(i0, i1, exclusive, written_soon, [&](std::size_t i) GDEM_LAMBDA_INLINE {
    const T hm = h * p.inv_mass[i];
    T vx = v[3 * i] + hm * f[3 * i], vy = v[3 * i + 1] + hm * f[3 * i + 1],
      vz = v[3 * i + 2] + hm * f[3 * i + 2];
    if (c.moving) {
      vx = c.s00 * vx + c.s01 * vy + c.s02 * vz;
      vy = c.s11 * vy + c.s12 * vz;
      vz = c.s22 * vz;
    }
    v[3 * i] = vx;
    v[3 * i + 1] = vy;
    v[3 * i + 2] = vz;
    if constexpr (SumKinetic) {
      const T m = p.mass[i];
      kxx += m * vx * vx;
      kxy += m * vx * vy;
      kxz += m * vx * vz;
      kyy += m * vy * vy;
      kyz += m * vy * vz;
      kzz += m * vz * vz;
    }
    if constexpr (NeedsSpin) {
      const T hi = h * p.inv_inertia[i];
      w[3 * i] += hi * tq[3 * i];
      w[3 * i + 1] += hi * tq[3 * i + 1];
      w[3 * i + 2] += hi * tq[3 * i + 2];
    }
  });
  k[0] = kxx, k[1] = kxy, k[2] = kxz, k[3] = kyy, k[4] = kyz, k[5] = kzz;
}

} // namespace gdem::detail
