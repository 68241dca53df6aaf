// gdem/integrate/detail/force_kernel.hpp — the fused force pass over a row range of the pair list.
//
// One pass over the rows [r0, r1) of a half list grouped by first index computes forces, torques,
// the contact virial and the contact counts. For each pair that interacts under the law's rule
// (|r_ij| < R_i + R_j + reach_beyond_contact(law); contact/concepts.hpp) it evaluates the contact
// law (in lane batches of `batch_size` for a lane_contact_law), adds F to i and -F to j
// when j is in [own0, own1) (otherwise the force on j goes to deferred[part of j]), advances
// history slot k together with pair k, sums the virial and the counts, and calls finish(i0, i1)
// once the particles [i0, i1) are complete (rows ordered: every pair i < j).
//
// The law's rule as the kernel applies it: a pair interacts when d^2 < (R_i + R_j + reach)^2; when
// history_resets<Law>, a vector history is zeroed when its pair stops interacting (touched[k] goes
// 1 -> 0) and a non-vector history is reset for every pair evaluated apart. It reads and writes
// only what kernel_view lists, never sees threads, and allocates only when its scratch grows. Each
// batch runs four passes: distances, gather, law, scatter.
#pragma once

#include "gdem/contact/concepts.hpp"
#include "gdem/contact/history.hpp"
#include "gdem/core/pair_list.hpp"
#include "gdem/core/particles.hpp"
#include "gdem/core/types.hpp"
#include "gdem/detail/hardware.hpp"
#include "gdem/detail/simd.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace gdem::detail {

/// Pair sums of a force pass (or of one part of it).
template <scalar T>
struct pair_totals {
  mat3<T> virial = mat3<T>::Zero();
  std::size_t touching = 0, bearing = 0;
};

/// A force and torque on particle j from a pair of another force part (see force_parts).
template <scalar T>
struct deferred_force {
  std::size_t j;
  T fx, fy, fz, tx, ty, tz;
};

/// What the kernel reads and writes: raw pointers into the particles, the pair list and its
/// histories and touched flags, with the cell matrix H and the velocity gradient L.
template <class Law>
struct kernel_view {
  using T = typename Law::scalar_type;
  const Law* law;
  std::size_t n;
  const vec3<T>* s;
  const T* radius;
  const vec3<T>* v;
  const vec3<T>* w;
  const T* mass;
  const index_pair* pairs;
  const std::uint32_t* row;
  typename Law::history_type* history;
  std::uint8_t* touched;
  const std::uint32_t* part_of; ///< particle -> force part (read for deferred forces only)
  T reach;                      ///< the law's reach beyond contact (reaches_beyond_contact only)
  mat3<T> h;
  mat3<T> l;
};

/// Pair geometry and kinematics for one contact (docs/theory.md §2), as the sampling passes
/// need it: r = r_ij (minimum image), dist = |r|; v_ij includes the affine term L r_ij when
/// `affine`; spins only with NeedsSpin.
template <bool NeedsSpin, scalar T>
GDEM_ALWAYS_INLINE contact_geometry<T> pair_geometry(const particles<T>& p, std::uint32_t i,
                                                     std::uint32_t j, const vec3<T>& r, T dist,
                                                     const mat3<T>& l, bool affine) {
  contact_geometry<T> g;
  g.n = r * (T(1) / dist);
  g.dist = dist;
  g.ri = p.radius[i];
  g.rj = p.radius[j];
  g.delta = g.ri + g.rj - dist;
  g.inv_rsum = T(1) / (g.ri + g.rj);
  g.meff = p.mass[i] * p.mass[j] / (p.mass[i] + p.mass[j]);
  g.vij = p.v[i] - p.v[j];
  if (affine)
    g.vij.noalias() += l * r;
  if constexpr (NeedsSpin) {
    g.wi = p.w[i];
    g.wj = p.w[j];
  } else {
    g.wi.setZero();
    g.wj.setZero();
  }
  return g;
}

/// Default of the kernel's `finish`: nothing to do when particles' forces are complete.
struct no_finish {
  void operator()(std::size_t, std::size_t) const noexcept {}
};

template <class Law>
class force_kernel {
public:
  using T = typename Law::scalar_type;
  using history_type = typename Law::history_type;
  /// Contacts per batch: structure of arrays, one lane per contact.
  static constexpr std::size_t batch_size = 64;
  static constexpr std::size_t prefetch_ahead = 16; ///< pairs ahead for the position prefetch
  /// Prefetch partners' records when the arrays the kernel gathers from exceed this size
  /// (docs/performance.md, "The design of the step").
  static constexpr std::size_t prefetch_bytes = std::size_t(3) << 20;

  struct batch {
    static constexpr std::size_t B = batch_size;
    alignas(64) T rx[B], ry[B], rz[B], d2[B], ri[B], rj[B], mi[B], mj[B];
    alignas(64) T vx[B], vy[B], vz[B], wix[B], wiy[B], wiz[B], wjx[B], wjy[B], wjz[B];
    alignas(64) T ux[B], uy[B], uz[B];
    alignas(64) T fx[B], fy[B], fz[B], tix[B], tiy[B], tiz[B], tjx[B], tjy[B], tjz[B], fn[B];
    std::uint32_t k[B];
    history_type h[B];
  };

  /// Scratch for `team` concurrent passes (slots 0 .. team - 1).
  void reserve(std::size_t team) {
    if (scratch_.size() < team)
      scratch_.resize(team);
  }

  /// The pass over rows [r0, r1) with scratch `slot`: forces and torques into f/tq (zeroed first
  /// when `zero`), contact virial and counts into tot. Forces on particles j outside [own0, own1)
  /// go to deferred[part of j]. Reduced coordinates are wrapped into [0,1), so a reduced
  /// difference lies in (-1, 1) and its minimum image is d - round_small(d).
  template <class Finish = no_finish>
  void run(const kernel_view<Law>& view, std::size_t slot, std::size_t r0, std::size_t r1,
           vec3<T>* f, vec3<T>* tq, bool zero, T history_dt, pair_totals<T>& tot,
           std::size_t own0 = 0, std::size_t own1 = std::size_t(-1),
           std::vector<deferred_force<T>>* deferred = nullptr, Finish finish = {}) {
    const std::size_t n = view.n;
    if (zero)
      for (std::size_t i = 0; i < n; ++i) {
        f[i].setZero();
        tq[i].setZero();
      }
    const cell_terms c{view.h, view.l};
    virial_sum w;
    std::size_t bearing = 0, touching = 0;
    std::vector<batch>& scratch = scratch_[slot];
    if (scratch.empty())
      scratch.resize(1);
    batch& s = scratch[0];
    const index_pair* pr = view.pairs;
    std::size_t k = view.row[r0];
    const std::size_t k_end = view.row[r1];
    std::size_t done = r0;                                     // particles [r0, done) are finished
    const bool prefetch = n * 17 * sizeof(T) > prefetch_bytes; // s, R, v', w, m, f, torque
    while (k < k_end) {
      const std::size_t m = distances(view, c, s, k, k_end, prefetch, f, tq, own0, own1);
      touching += m;
      gather(view, s, m);
      evaluate(view, c, s, m, history_dt);
      scatter(view, s, m, f, tq, own0, own1, deferred, w, bearing);
      // With every pair stored as i < j in row i, the rows below the next pair's are complete,
      // and so are the forces on the particles below it.
      const std::size_t upto = k < k_end ? std::size_t(pr[k].i) : r1;
      if (upto > done) {
        finish(done, upto);
        done = upto;
      }
    }
    if (r1 > done)
      finish(done, r1);
    mat3<T> virial;
    virial << w.w00, w.w01, w.w02, w.w10, w.w11, w.w12, w.w20, w.w21, w.w22;
    const std::size_t m = touching;
    tot.virial = virial;
    tot.touching = m;
    tot.bearing = bearing;
  }

private:
  static constexpr bool lanes = lane_contact_law<Law>;
  static constexpr bool vec_history = std::same_as<history_type, vec3<T>>;

  /// H (upper triangular) and L in scalars.
  struct cell_terms {
    T h00, h01, h02, h11, h12, h22;
    T l00, l01, l02, l10, l11, l12, l20, l21, l22;
    cell_terms(const mat3<T>& hm, const mat3<T>& l)
        : h00(hm(0, 0)), h01(hm(0, 1)), h02(hm(0, 2)), h11(hm(1, 1)), h12(hm(1, 2)), h22(hm(2, 2)),
          l00(l(0, 0)), l01(l(0, 1)), l02(l(0, 2)), l10(l(1, 0)), l11(l(1, 1)), l12(l(1, 2)),
          l20(l(2, 0)), l21(l(2, 1)), l22(l(2, 2)) {}
  };
  /// The running contact virial sum r_ij (x) f_ij in scalars.
  struct virial_sum {
    T w00 = 0, w01 = 0, w02 = 0, w10 = 0, w11 = 0, w12 = 0, w20 = 0, w21 = 0, w22 = 0;
  };

  /// Pair k's partner records for the gather and scatter below, and the positions of a pair
  /// further down the list: the partners are scattered over a window of the particle arrays that
  /// outgrows the caches for large systems (small systems stay in cache, where the hints only
  /// cost instructions).
  GDEM_ALWAYS_INLINE static void prefetch_pair(const kernel_view<Law>& view, std::size_t k,
                                               std::size_t k_end, const vec3<T>* f,
                                               const vec3<T>* tq, std::size_t own0,
                                               std::size_t own1) noexcept {
    const index_pair* pr = view.pairs;
    const std::size_t kn = std::min(k + prefetch_ahead, k_end - 1);
    const std::uint32_t jn = pr[kn].j;
    GDEM_PREFETCH(&view.s[jn], 0);
    GDEM_PREFETCH(&view.radius[jn], 0);
    if constexpr (vec_history) // read by the gather and written by the scatter
      GDEM_PREFETCH(&view.history[kn], 1);
    const std::uint32_t j = pr[k].j;
    GDEM_PREFETCH(&view.v[j], 0);
    GDEM_PREFETCH(&view.mass[j], 0);
    if constexpr (Law::needs_spin)
      GDEM_PREFETCH(&view.w[j], 0);
    if (j >= own0 && j < own1) { // another thread's particle is deferred, not written
      GDEM_PREFETCH(&f[j], 1);
      if constexpr (Law::needs_spin)
        GDEM_PREFETCH(&tq[j], 1);
    }
  }

  /// Lanes of the distance pass's packs (detail/simd.hpp); 1: scalar only.
  static constexpr std::size_t W = simd::lanes<T> > 1 ? simd::lanes<T> : 1;

  /// r_ij = H (s_i - s_j - round(s_i - s_j)) and |r_ij|^2 of one pair, and whether it touches;
  /// scalars, or packs of W pairs (the same operations lane by lane).
  template <class V>
  GDEM_ALWAYS_INLINE static void separation(const cell_terms& c, V dx, V dy, V dz, V& rx, V& ry,
                                            V& rz, V& d2) noexcept {
    if constexpr (std::same_as<V, T>) {
      dx -= detail::round_small(dx);
      dy -= detail::round_small(dy);
      dz -= detail::round_small(dz);
    } else {
      dx -= simd::round_small(dx);
      dy -= simd::round_small(dy);
      dz -= simd::round_small(dz);
    }
    rz = c.h22 * dz;
    ry = c.h11 * dy + c.h12 * dz;
    rx = c.h00 * dx + c.h01 * dy + c.h02 * dz;
    d2 = rx * rx + ry * ry + rz * rz;
  }

  /// Append pair k to the batch at m (kept when touch = 1: m advances by touch) and keep its
  /// history: a vector history is zeroed when its pair touched at its last evaluation and is
  /// apart now (touched[k]: a rare, predictable branch), a non-vector one is copied to the batch
  /// and reset.
  GDEM_ALWAYS_INLINE static void keep_pair(const kernel_view<Law>& view, batch& s, std::size_t k,
                                           std::size_t& m, T rx, T ry, T rz, T d2,
                                           std::uint32_t touch) noexcept {
    s.rx[m] = rx;
    s.ry[m] = ry;
    s.rz[m] = rz;
    s.d2[m] = d2;
    s.k[m] = static_cast<std::uint32_t>(k);
    if constexpr (Law::has_history) {
      auto* hist = view.history;
      if constexpr (vec_history) {
        // The spring resets when the contact opens (docs/theory.md §2). Only a pair that
        // touched at its last evaluation can have one (touched), so the springs of pairs
        // apart are neither read nor rewritten here; a pair changes state rarely, so this
        // branch is predictable (one on `touch` itself is not).
        if (view.touched[k] != touch) [[unlikely]] {
          view.touched[k] = static_cast<std::uint8_t>(touch);
          if (history_resets<Law> && touch == 0)
            hist[k].setZero();
        }
      } else {
        s.h[m] = hist[k];
        if constexpr (history_resets<Law>)
          hist[k] = contact_history<Law>::zero();
      }
    }
    m += touch;
  }

  /// 1. Distances of the next pairs until the batch is full; returns the number of touching
  /// pairs appended. Pairs go W at a time through packs while W more fit, then one at a time;
  /// every pair is written and kept by advancing the count (no data-dependent branch).
  GDEM_ALWAYS_INLINE static std::size_t distances(const kernel_view<Law>& view, const cell_terms& c,
                                                  batch& s, std::size_t& k, std::size_t k_end,
                                                  bool prefetch, const vec3<T>* f,
                                                  const vec3<T>* tq, std::size_t own0,
                                                  std::size_t own1) noexcept {
    const index_pair* pr = view.pairs;
    const vec3<T>* ps = view.s;
    const T* prad = view.radius;
    T reach = T(0);
    if constexpr (reaches_beyond_contact<Law>)
      reach = view.reach;
    std::size_t m = 0;
#if GDEM_SIMD
    if constexpr (W > 1) {
      using P = simd::pack<T>;
      while (k + W <= k_end && m + W <= batch_size) {
        P dx, dy, dz, rsum;
        for (std::size_t l = 0; l < W; ++l) { // the lanes' loads (SSE2 and AVX have no gather)
          const std::uint32_t pi = pr[k + l].i, pj = pr[k + l].j;
          const T* a = ps[pi].data();
          const T* b = ps[pj].data();
          dx[l] = a[0] - b[0];
          dy[l] = a[1] - b[1];
          dz[l] = a[2] - b[2];
          rsum[l] = prad[pi] + prad[pj];
        }
        if constexpr (reaches_beyond_contact<Law>)
          rsum += reach;
        P rx, ry, rz, d2;
        separation(c, dx, dy, dz, rx, ry, rz, d2);
        const auto touch = d2 < rsum * rsum; // lanes of all ones or zero
        for (std::size_t l = 0; l < W; ++l, ++k) {
          if (prefetch)
            prefetch_pair(view, k, k_end, f, tq, own0, own1);
          std::uint32_t t = static_cast<std::uint32_t>(touch[l] & 1);
          detail::opaque(t);
          keep_pair(view, s, k, m, rx[l], ry[l], rz[l], d2[l], t);
        }
      }
    }
#endif
    for (; k < k_end && m < batch_size; ++k) {
      if (prefetch)
        prefetch_pair(view, k, k_end, f, tq, own0, own1);
      const std::uint32_t pi = pr[k].i, pj = pr[k].j;
      const T* a = ps[pi].data();
      const T* b = ps[pj].data();
      T rx, ry, rz, d2;
      separation(c, a[0] - b[0], a[1] - b[1], a[2] - b[2], rx, ry, rz, d2);
      T rsum = prad[pi] + prad[pj];
      if constexpr (reaches_beyond_contact<Law>)
        rsum += reach;
      std::uint32_t touch = d2 < rsum * rsum ? 1u : 0u;
      detail::opaque(touch); // a register value: no branch on the comparison
      keep_pair(view, s, k, m, rx, ry, rz, d2, touch);
    }
    return m;
  }

  /// 2. Gather the particles' radii, masses, velocities, spins and histories into the batch.
  GDEM_ALWAYS_INLINE static void gather(const kernel_view<Law>& view, batch& s,
                                        std::size_t m) noexcept {
    const index_pair* pr = view.pairs;
    const vec3<T>* pv = view.v;
    const vec3<T>* pw = view.w;
    const T* prad = view.radius;
    const T* pm = view.mass;
    const auto* hist = view.history;
    for (std::size_t q = 0; q < m; ++q) {
      const index_pair p = pr[s.k[q]];
      const T* vi = pv[p.i].data();
      const T* vj = pv[p.j].data();
      s.ri[q] = prad[p.i];
      s.rj[q] = prad[p.j];
      s.mi[q] = pm[p.i];
      s.mj[q] = pm[p.j];
      s.vx[q] = vi[0] - vj[0];
      s.vy[q] = vi[1] - vj[1];
      s.vz[q] = vi[2] - vj[2];
      if constexpr (Law::needs_spin) {
        const T* wi = pw[p.i].data();
        const T* wj = pw[p.j].data();
        s.wix[q] = wi[0];
        s.wiy[q] = wi[1];
        s.wiz[q] = wi[2];
        s.wjx[q] = wj[0];
        s.wjy[q] = wj[1];
        s.wjz[q] = wj[2];
      }
      if constexpr (vec_history) {
        const vec3<T>& u = hist[s.k[q]];
        if constexpr (lanes) {
          s.ux[q] = u[0];
          s.uy[q] = u[1];
          s.uz[q] = u[2];
        } else
          s.h[q] = u;
      }
    }
  }

  /// 3. Geometry and law lane by lane (docs/theory.md §2): for a lane_contact_law a branch-free
  /// loop the compiler vectorises across contacts; otherwise law.evaluate() per contact. One
  /// division gives 1/|r|, 1/(R_i + R_j) and 1/(m_i + m_j); v_ij gets the affine term L r_ij.
  GDEM_ALWAYS_INLINE static void evaluate(const kernel_view<Law>& view, const cell_terms& l,
                                          batch& s, std::size_t m, T history_dt) noexcept {
    const Law& law = *view.law;
    for (std::size_t q = 0; q < m; ++q) {
      contact_lane<T> c{};
      const T rx = s.rx[q], ry = s.ry[q], rz = s.rz[q];
      const T dist = std::sqrt(s.d2[q]);
      const T rsum = s.ri[q] + s.rj[q], msum = s.mi[q] + s.mj[q];
      const T qd = T(1) / (dist * rsum * msum);
      const T inv = rsum * msum * qd;
      c.nx = rx * inv;
      c.ny = ry * inv;
      c.nz = rz * inv;
      c.dist = dist;
      c.delta = rsum - dist;
      c.ri = s.ri[q];
      c.rj = s.rj[q];
      c.inv_rsum = dist * msum * qd;
      c.meff = s.mi[q] * s.mj[q] * (dist * rsum * qd);
      c.vx = s.vx[q] + (l.l00 * rx + l.l01 * ry + l.l02 * rz);
      c.vy = s.vy[q] + (l.l10 * rx + l.l11 * ry + l.l12 * rz);
      c.vz = s.vz[q] + (l.l20 * rx + l.l21 * ry + l.l22 * rz);
      if constexpr (Law::needs_spin) {
        c.wix = s.wix[q];
        c.wiy = s.wiy[q];
        c.wiz = s.wiz[q];
        c.wjx = s.wjx[q];
        c.wjy = s.wjy[q];
        c.wjz = s.wjz[q];
      }
      if constexpr (lanes) {
        if constexpr (vec_history) {
          c.ux = s.ux[q];
          c.uy = s.uy[q];
          c.uz = s.uz[q];
        }
        law.evaluate_lane(c, history_dt);
        if constexpr (vec_history) {
          s.ux[q] = c.ux;
          s.uy[q] = c.uy;
          s.uz[q] = c.uz;
        }
      } else {
        set_result(c, law.evaluate(geometry_of(c), s.h[q], history_dt));
      }
      s.fx[q] = c.fx;
      s.fy[q] = c.fy;
      s.fz[q] = c.fz;
      s.tix[q] = c.tix;
      s.tiy[q] = c.tiy;
      s.tiz[q] = c.tiz;
      s.tjx[q] = c.tjx;
      s.tjy[q] = c.tjy;
      s.tjz[q] = c.tjz;
      s.fn[q] = c.fn;
    }
  }

  /// 4. Scatter forces and torques, write histories back, sum the virial and the force-bearing
  /// count.
  GDEM_ALWAYS_INLINE static void scatter(const kernel_view<Law>& view, const batch& s,
                                         std::size_t m, vec3<T>* f, vec3<T>* tq, std::size_t own0,
                                         std::size_t own1, std::vector<deferred_force<T>>* deferred,
                                         virial_sum& w, std::size_t& bearing) {
    const index_pair* pr = view.pairs;
    auto* hist = view.history;
    for (std::size_t q = 0; q < m; ++q) {
      const std::uint32_t kk = s.k[q];
      const std::uint32_t i = pr[kk].i, j = pr[kk].j;
      const T fx = s.fx[q], fy = s.fy[q], fz = s.fz[q];
      T* fi = f[i].data();
      fi[0] += fx;
      fi[1] += fy;
      fi[2] += fz;
      if constexpr (Law::needs_spin) {
        T* ti = tq[i].data();
        ti[0] += s.tix[q];
        ti[1] += s.tiy[q];
        ti[2] += s.tiz[q];
      }
      if (j >= own0 && j < own1) [[likely]] {
        T* fj = f[j].data();
        // (fj -= fx here and fj += (-fx) from a bucket are bitwise the same, so the direct and
        // the deferred route give one result; this needs no FMA contraction of the scatter.)
        fj[0] -= fx;
        fj[1] -= fy;
        fj[2] -= fz;
        if constexpr (Law::needs_spin) {
          T* tj = tq[j].data();
          tj[0] += s.tjx[q];
          tj[1] += s.tjy[q];
          tj[2] += s.tjz[q];
        }
      } else if constexpr (Law::needs_spin) { // to the bucket of j's part
        deferred[view.part_of[j]].push_back({j, -fx, -fy, -fz, s.tjx[q], s.tjy[q], s.tjz[q]});
      } else {
        deferred[view.part_of[j]].push_back({j, -fx, -fy, -fz, T(0), T(0), T(0)});
      }
      if constexpr (Law::has_history) {
        if constexpr (lanes && vec_history)
          hist[kk] = vec3<T>(s.ux[q], s.uy[q], s.uz[q]);
        else
          hist[kk] = s.h[q];
      }
      const T rx = s.rx[q], ry = s.ry[q], rz = s.rz[q];
      w.w00 += rx * fx;
      w.w01 += rx * fy;
      w.w02 += rx * fz;
      w.w10 += ry * fx;
      w.w11 += ry * fy;
      w.w12 += ry * fz;
      w.w20 += rz * fx;
      w.w21 += rz * fy;
      w.w22 += rz * fz;
      bearing += s.fn[q] > T(0) ? 1 : 0;
    }
  }

  std::vector<std::vector<batch>> scratch_; ///< per slot: one batch
};

} // namespace gdem::detail
