// gdem/neighbour/verlet_list.hpp — Verlet list with a skin, built by linked cells.
//
// The list holds every pair closer than r_c + skin at build time. It stays valid while no pair
// separation can have shrunk by more than the skin. With build-time cell H_b and reduced
// displacements ds_i since the build (minimum image), a pair separation now is
//   r_ij = (H H_b^-1) (r_ij^b + H_b (ds_i - ds_j)),
// so the list is rebuilt when (the criterion, conservative under cell deformation)
//   2 max_i |H_b ds_i| + ||H H_b^-1 - I||_2 (r_c + skin) > skin,
// and after every flip or reordering (`force`). Rebuilds are counted.
#pragma once

#include "gdem/core/linalg.hpp"
#include "gdem/neighbour/linked_cells.hpp"

namespace gdem {

template <scalar T = double>
class verlet_list {
public:
  using scalar_type = T;
  static constexpr const char* name = "verlet_list";

  explicit verlet_list(T skin = T(0.2)) : skin_(skin) {
    detail::require(skin >= T(0), "neighbour.skin", "must be >= 0");
  }

  bool update(const particles<T>& p, const triclinic_cell<T>& c, T cutoff, bool force,
              pair_vector& out) {
    if (!force && built_ && p.size() == s_build_.size() && !exceeded(p, c, cutoff))
      return false;
    binning_.build_pairs(p, c, cutoff + skin_, out);
    s_build_.assign(p.s.begin(), p.s.end());
    h_build_ = c.h();
    h_build_inv_ = c.h_inv();
    built_ = true;
    ++rebuilds_;
    return true;
  }

  /// The rebuild criterion (see the header comment).
  [[nodiscard]] bool exceeded(const particles<T>& p, const triclinic_cell<T>& c, T cutoff) const {
    const T strain = spectral_norm<T>(c.h() * h_build_inv_ - mat3<T>::Identity());
    const T budget = skin_ - strain * (cutoff + skin_);
    if (budget <= T(0))
      return true;
    const T limit2 = T(0.25) * budget * budget; // 2 max|d| > budget  <=>  max|d|^2 > budget^2/4
    // Branch-free maximum over all particles (vectorisable), compared once.
    const T b00 = h_build_(0, 0), b01 = h_build_(0, 1), b02 = h_build_(0, 2), b11 = h_build_(1, 1),
            b12 = h_build_(1, 2), b22 = h_build_(2, 2);
    const T* s = p.s.data()->data();
    const T* s0 = s_build_.data()->data();
    T max2 = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      T d[3];
      for (int k = 0; k < 3; ++k) {
        const T x = s[3 * i + k] - s0[3 * i + k];
        d[k] = x - (T(x > T(0.5)) - T(x < T(-0.5)));
      }
      const T dx = b00 * d[0] + b01 * d[1] + b02 * d[2], dy = b11 * d[1] + b12 * d[2],
              dz = b22 * d[2];
      max2 = std::max(max2, dx * dx + dy * dy + dz * dz);
    }
    return max2 > limit2;
  }

  [[nodiscard]] std::size_t rebuild_count() const noexcept { return rebuilds_; }
  [[nodiscard]] T skin() const noexcept { return skin_; }

private:
  T skin_;
  bool built_ = false;
  detail::cell_binning<T> binning_;
  typename particles<T>::vec_array s_build_;
  mat3<T> h_build_ = mat3<T>::Identity(), h_build_inv_ = mat3<T>::Identity();
  std::size_t rebuilds_ = 0;
};

} // namespace gdem
