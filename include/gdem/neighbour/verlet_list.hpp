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
namespace detail {

/// Positions and cell at a list build, and the test of whether a list built then may now miss a
/// pair (the header comment): for a list of every pair within r_list at build time to still hold
/// every pair now closer than r_list - margin, it suffices that
///   2 max_i |H_b ds_i| + ||H H_b^-1 - I||_2 r_list <= margin.
template <scalar T>
class displacement_reference {
public:
  void record(const particles<T>& p, const triclinic_cell<T>& c) {
    s_.assign(p.s.begin(), p.s.end());
    h_ = c.h();
    h_inv_ = c.h_inv();
  }
  [[nodiscard]] std::size_t size() const noexcept { return s_.size(); }

  /// True when the list may miss a pair (the inequality above fails).
  [[nodiscard]] bool exceeded(const particles<T>& p, const triclinic_cell<T>& c, T r_list,
                              T margin) const {
    const T strain = spectral_norm<T>(c.h() * h_inv_ - mat3<T>::Identity());
    const T budget = margin - strain * r_list;
    if (budget <= T(0))
      return true;
    const T limit2 = T(0.25) * budget * budget; // 2 max|d| > budget  <=>  max|d|^2 > budget^2/4
    // Branch-free maximum over all particles (vectorisable), compared once.
    const T b00 = h_(0, 0), b01 = h_(0, 1), b02 = h_(0, 2), b11 = h_(1, 1), b12 = h_(1, 2),
            b22 = h_(2, 2);
    const T* s = p.s.data()->data();
    const T* s0 = s_.data()->data();
    T max2 = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      T d[3];
      for (int k = 0; k < 3; ++k) {
        const T x = s[3 * i + k] - s0[3 * i + k];
        d[k] = x - detail::round_small(x);
      }
      const T dx = b00 * d[0] + b01 * d[1] + b02 * d[2], dy = b11 * d[1] + b12 * d[2],
              dz = b22 * d[2];
      max2 = std::max(max2, dx * dx + dy * dy + dz * dz);
    }
    return max2 > limit2;
  }

private:
  typename particles<T>::vec_array s_;
  mat3<T> h_ = mat3<T>::Identity(), h_inv_ = mat3<T>::Identity();
};

} // namespace detail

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
    if (!force && built_ && p.size() == reference_.size() && !exceeded(p, c, cutoff))
      return false;
    binning_.build_pairs(p, c, cutoff + skin_, out);
    reference_.record(p, c);
    built_ = true;
    ++rebuilds_;
    return true;
  }

  /// The rebuild criterion (see the header comment).
  [[nodiscard]] bool exceeded(const particles<T>& p, const triclinic_cell<T>& c, T cutoff) const {
    return reference_.exceeded(p, c, cutoff + skin_, skin_);
  }

  [[nodiscard]] std::size_t rebuild_count() const noexcept { return rebuilds_; }
  [[nodiscard]] T skin() const noexcept { return skin_; }

private:
  T skin_;
  bool built_ = false;
  detail::cell_binning<T> binning_;
  detail::displacement_reference<T> reference_;
  std::size_t rebuilds_ = 0;
};

} // namespace gdem
