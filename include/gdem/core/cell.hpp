// gdem/core/cell.hpp — the fully periodic triclinic cell (docs/theory.md §3).
//
// Contract
//   H is upper triangular, its columns are the lattice vectors a = (Lx,0,0), b = (xy,Ly,0),
//   c = (xz,yz,Lz); positions are r = H s with reduced coordinates s in [0,1)^3; V = det H.
//   Minimum image: s_ij = s_i - s_j - round(s_i - s_j), r_ij = H s_ij. This is the unique nearest
//   image whenever |r_ij| is below half the smallest perpendicular width (width_k = V / |other two
//   columns crossed|); `check_cutoff` enforces that condition.
//   Flips (lattice reduction) are unimodular changes of basis H' = H M that never move a particle:
//   s' = M^-1 s, wrapped. The continuous deformation gradient F = H M_tot^-1 H_init^-1 is not
//   touched by flips (M_tot is the product of all flips).
// Units: lengths in the mean diameter a.
#pragma once

#include "gdem/core/types.hpp"

#include <array>
#include <cmath>
#include <sstream>

namespace gdem {

/// Inverse of a unimodular integer matrix (exact: the adjugate, det = +-1).
inline int_mat3 unimodular_inverse(const int_mat3& m) {
  int_mat3 adj;
  adj(0, 0) = m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1);
  adj(0, 1) = m(0, 2) * m(2, 1) - m(0, 1) * m(2, 2);
  adj(0, 2) = m(0, 1) * m(1, 2) - m(0, 2) * m(1, 1);
  adj(1, 0) = m(1, 2) * m(2, 0) - m(1, 0) * m(2, 2);
  adj(1, 1) = m(0, 0) * m(2, 2) - m(0, 2) * m(2, 0);
  adj(1, 2) = m(0, 2) * m(1, 0) - m(0, 0) * m(1, 2);
  adj(2, 0) = m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0);
  adj(2, 1) = m(0, 1) * m(2, 0) - m(0, 0) * m(2, 1);
  adj(2, 2) = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
  const long long det = m(0, 0) * adj(0, 0) + m(0, 1) * adj(1, 0) + m(0, 2) * adj(2, 0);
  if (det != 1 && det != -1)
    throw std::logic_error("unimodular_inverse: det != +-1");
  return det * adj;
}

template <scalar T = double>
class triclinic_cell {
public:
  using scalar_type = T;

  triclinic_cell() : triclinic_cell(mat3<T>::Identity()) {}
  explicit triclinic_cell(const mat3<T>& h) { reset(h); }
  /// Orthorhombic cell Lx x Ly x Lz.
  triclinic_cell(T lx, T ly, T lz) {
    mat3<T> h = mat3<T>::Zero();
    h.diagonal() << lx, ly, lz;
    reset(h);
  }

  /// Restart from a new cell: it becomes the reference of F (F = I) and the flip product is reset.
  void reset(const mat3<T>& h) {
    set_h(h);
    h_init_ = h_;
    m_tot_.setIdentity();
  }

  /// A cell exactly as saved: H, the reference of F and the flip product (a restart).
  void restore(const mat3<T>& h, const mat3<T>& h_init, const int_mat3& m_tot) {
    set_h(h);
    h_init_ = h_init;
    m_tot_ = m_tot;
  }

  /// Replace H by a continuously deformed cell (flips are not applied here).
  void set_h(const mat3<T>& h) {
    detail::require(h(1, 0) == T(0) && h(2, 0) == T(0) && h(2, 1) == T(0), "cell.H",
                    "must be upper triangular");
    detail::require(h(0, 0) > T(0) && h(1, 1) > T(0) && h(2, 2) > T(0), "cell.H",
                    "diagonal (Lx, Ly, Lz) must be positive");
    h_ = h;
    update_derived();
  }

  [[nodiscard]] const mat3<T>& h() const noexcept { return h_; }
  [[nodiscard]] const mat3<T>& h_inv() const noexcept { return h_inv_; }
  [[nodiscard]] T volume() const noexcept { return volume_; }
  [[nodiscard]] const mat3<T>& h_init() const noexcept { return h_init_; }
  [[nodiscard]] const int_mat3& flip_product() const noexcept { return m_tot_; }

  /// Perpendicular width along lattice direction k: distance between the two faces spanned by the
  /// other two lattice vectors. Equals 1 / |row k of H^-1|.
  [[nodiscard]] T width(int k) const noexcept { return widths_[static_cast<std::size_t>(k)]; }
  [[nodiscard]] T min_width() const noexcept {
    return std::min({widths_[0], widths_[1], widths_[2]});
  }

  [[nodiscard]] vec3<T> to_real(const vec3<T>& s) const noexcept { return h_ * s; }
  [[nodiscard]] vec3<T> to_reduced(const vec3<T>& r) const noexcept { return h_inv_ * r; }

  /// Map a reduced coordinate into [0,1). Fast path for points at most one period outside.
  [[nodiscard]] GDEM_ALWAYS_INLINE static vec3<T> wrap(vec3<T> s) noexcept {
    for (int k = 0; k < 3; ++k) {
      if (s[k] < T(0))
        s[k] += T(1);
      else if (s[k] >= T(1))
        s[k] -= T(1);
      if (!(s[k] >= T(0) && s[k] < T(1))) { // far outside (or NaN): general case
        s[k] -= std::floor(s[k]);
        if (s[k] >= T(1)) // floor rounding for tiny negative values
          s[k] = T(0);
      }
    }
    return s;
  }

  /// Minimum-image reduced separation for wrapped coordinates (both in [0,1)): the difference
  /// lies in (-1, 1) and round() is detail::round_small (branch-free, no libm call).
  [[nodiscard]] GDEM_ALWAYS_INLINE static vec3<T>
  min_image_reduced_wrapped(const vec3<T>& si, const vec3<T>& sj) noexcept {
    vec3<T> d = si - sj;
    for (int k = 0; k < 3; ++k)
      d[k] -= detail::round_small(d[k]);
    return d;
  }

  /// H d for upper-triangular H (6 multiplications).
  [[nodiscard]] vec3<T> to_real_fast(const vec3<T>& d) const noexcept {
    return {h_(0, 0) * d[0] + h_(0, 1) * d[1] + h_(0, 2) * d[2], h_(1, 1) * d[1] + h_(1, 2) * d[2],
            h_(2, 2) * d[2]};
  }

  /// Minimum-image reduced separation s_i - s_j - round(s_i - s_j).
  [[nodiscard]] static vec3<T> min_image_reduced(const vec3<T>& si, const vec3<T>& sj) noexcept {
    vec3<T> d = si - sj;
    for (int k = 0; k < 3; ++k)
      d[k] -= std::nearbyint(d[k]);
    return d;
  }

  /// Minimum-image branch vector r_ij = r_i - r_j.
  [[nodiscard]] vec3<T> min_image(const vec3<T>& si, const vec3<T>& sj) const noexcept {
    return h_ * min_image_reduced(si, sj);
  }

  /// Throws parameter_error unless `cutoff` is below half the smallest perpendicular width.
  void check_cutoff(T cutoff, const char* name = "neighbour.cutoff") const {
    if (!(cutoff < T(0.5) * min_width())) {
      std::ostringstream os;
      os << "cutoff " << cutoff << " must be below half the smallest cell width ("
         << T(0.5) * min_width() << "); use a larger cell or fewer neighbours per cell";
      throw parameter_error(name, os.str());
    }
  }

  /// Continuous deformation gradient F = H M_tot^-1 H_init^-1 (docs/theory.md §3).
  [[nodiscard]] mat3<T> deformation_gradient() const {
    const mat3<T> m_inv = unimodular_inverse(m_tot_).cast<T>();
    return h_ * m_inv * h_init_.inverse();
  }

  /// True if some tilt exceeds `threshold` times the length it is measured against
  /// (xy/Lx, xz/Lx, yz/Ly). LAMMPS fix nh flips at 0.6 of the length; a reduced cell has <= 0.5.
  [[nodiscard]] bool needs_flip(T threshold = T(0.6)) const noexcept {
    return std::abs(h_(0, 1)) > threshold * h_(0, 0) || std::abs(h_(0, 2)) > threshold * h_(0, 0) ||
           std::abs(h_(1, 2)) > threshold * h_(1, 1);
  }

  /// Lattice reduction (docs/theory.md §3): yz first (c -= k b), then xz (c -= k a), then xy
  /// (b -= k a), k = round(tilt/length), repeated until every tilt is within half its length.
  /// Returns the unimodular M with H_new = H_old M (identity if nothing changed). Positions do not
  /// move: callers must map reduced coordinates with `apply_flip_to_reduced` and rebuild lists.
  int_mat3 reduce() {
    int_mat3 m = int_mat3::Identity();
    mat3<T> h = h_;
    for (int iter = 0; iter < 8; ++iter) {
      bool changed = false;
      const auto k_yz = static_cast<long long>(std::nearbyint(h(1, 2) / h(1, 1)));
      if (k_yz != 0) {
        h.col(2) -= T(k_yz) * h.col(1);
        int_mat3 step = int_mat3::Identity();
        step(1, 2) = -k_yz;
        m = m * step;
        changed = true;
      }
      const auto k_xz = static_cast<long long>(std::nearbyint(h(0, 2) / h(0, 0)));
      if (k_xz != 0) {
        h.col(2) -= T(k_xz) * h.col(0);
        int_mat3 step = int_mat3::Identity();
        step(0, 2) = -k_xz;
        m = m * step;
        changed = true;
      }
      const auto k_xy = static_cast<long long>(std::nearbyint(h(0, 1) / h(0, 0)));
      if (k_xy != 0) {
        h.col(1) -= T(k_xy) * h.col(0);
        int_mat3 step = int_mat3::Identity();
        step(0, 1) = -k_xy;
        m = m * step;
        changed = true;
      }
      if (!changed)
        break;
    }
    if (m != int_mat3::Identity()) {
      // Keep exact zeros below the diagonal despite round-off in the column operations.
      h(1, 0) = h(2, 0) = h(2, 1) = T(0);
      h_ = h;
      update_derived();
      m_tot_ = m_tot_ * m;
    }
    return m;
  }

  /// s' = M^-1 s, wrapped into [0,1): the same point r in the new basis.
  [[nodiscard]] static vec3<T> apply_flip_to_reduced(const int_mat3& m_inv, const vec3<T>& s) {
    return wrap(m_inv.cast<T>() * s);
  }

private:
  void update_derived() {
    volume_ = h_(0, 0) * h_(1, 1) * h_(2, 2);
    // Upper-triangular inverse in closed form.
    h_inv_.setZero();
    h_inv_(0, 0) = T(1) / h_(0, 0);
    h_inv_(1, 1) = T(1) / h_(1, 1);
    h_inv_(2, 2) = T(1) / h_(2, 2);
    h_inv_(0, 1) = -h_(0, 1) / (h_(0, 0) * h_(1, 1));
    h_inv_(1, 2) = -h_(1, 2) / (h_(1, 1) * h_(2, 2));
    h_inv_(0, 2) = (h_(0, 1) * h_(1, 2) - h_(0, 2) * h_(1, 1)) / (h_(0, 0) * h_(1, 1) * h_(2, 2));
    for (int k = 0; k < 3; ++k)
      widths_[static_cast<std::size_t>(k)] = T(1) / h_inv_.row(k).norm();
  }

  mat3<T> h_ = mat3<T>::Identity();
  mat3<T> h_inv_ = mat3<T>::Identity();
  mat3<T> h_init_ = mat3<T>::Identity();
  int_mat3 m_tot_ = int_mat3::Identity();
  std::array<T, 3> widths_{1, 1, 1};
  T volume_ = 1;
};

} // namespace gdem
