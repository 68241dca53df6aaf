// gdem/neighbour/linked_cells.hpp — binning in reduced coordinates, rebuilt every step.
//
// Bins are boxes in s-space; along lattice direction k there are nb_k = floor(width_k / r_c) bins,
// so the perpendicular distance between bin faces is >= r_c. For |r_ij| < r_c the reduced
// separation obeys |ds_k| = |(H^-1 r_ij)_k| <= |r_ij| / width_k < 1/nb_k: partners lie in the same
// or an adjacent bin (with periodic wrap). Valid for any cell with r_c below half the smallest
// width, however tilted (docs/theory.md §3). With fewer than three bins along a direction the
// stencil is deduplicated, so each pair of bins, and hence each pair, is visited once.
#pragma once

#include "gdem/detail/parallel.hpp"
#include "gdem/neighbour/concepts.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace gdem {
namespace detail {

template <scalar T>
class cell_binning {
public:
  /// Bin the particles and append every pair with minimum-image distance < rc to `out`. With
  /// `threads` > 1 (OpenMP), each thread collects the pairs of a contiguous range of bins and the
  /// ranges are joined in bin order: the same list, in the same order, for any thread count.
  void build_pairs(const particles<T>& p, const triclinic_cell<T>& c, T rc, pair_vector& out,
                   unsigned threads = 1) {
    out.clear();
    bin(p, c, rc);
    const auto nbins = static_cast<std::size_t>(nb_[0] * nb_[1] * nb_[2]);
    const bool split = threads > 1 && p.size() >= 4096 && nbins >= 4 * std::size_t(threads);
    collect_in_order(split ? threads : 1u, nbins, parts_, out,
                     [&](std::size_t a0, std::size_t a1, pair_vector& o) {
                       pairs_of_bins(p, c, rc, static_cast<int>(a0), static_cast<int>(a1), o);
                     });
  }

  [[nodiscard]] std::array<int, 3> bins() const noexcept { return nb_; }

private:
  /// The pairs whose first bin (in the order of the bins) is in [a_begin, a_end), appended.
  void pairs_of_bins(const particles<T>& p, const triclinic_cell<T>& c, T rc, int a_begin,
                     int a_end, pair_vector& out) const {
    const T rc2 = rc * rc;
    for (int a = a_begin; a < a_end; ++a) {
      const int ax = a % nb_[0], ay = (a / nb_[0]) % nb_[1], az = a / (nb_[0] * nb_[1]);
      // Unique neighbour bins of a (including a itself).
      std::array<int, 27> nbrs{};
      int count = 0;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int bx = (ax + dx + nb_[0]) % nb_[0];
            const int by = (ay + dy + nb_[1]) % nb_[1];
            const int bz = (az + dz + nb_[2]) % nb_[2];
            const int b = bx + nb_[0] * (by + nb_[1] * bz);
            if (b < a)
              continue; // each unordered pair of bins once
            if (std::find(nbrs.begin(), nbrs.begin() + count, b) == nbrs.begin() + count)
              nbrs[static_cast<std::size_t>(count++)] = b;
          }
      const std::uint32_t a0 = start_[static_cast<std::size_t>(a)];
      const std::uint32_t a1 = start_[static_cast<std::size_t>(a) + 1];
      const vec3<T>* s = p.s.data();
      for (int q = 0; q < count; ++q) {
        const int b = nbrs[static_cast<std::size_t>(q)];
        const std::uint32_t b0 = start_[static_cast<std::size_t>(b)];
        const std::uint32_t b1 = start_[static_cast<std::size_t>(b) + 1];
        // Every candidate of the bin pair is written and the count advances by the test (no
        // branch; room for all of them, then one shrink). The arithmetic is that of
        // min_image_reduced_wrapped and to_real_fast, with i's position loaded once
        // (docs/performance.md, "Lists").
        const std::size_t base = out.size();
        out.resize(base + std::size_t(a1 - a0) * (b1 - b0));
        index_pair* dst = out.data() + base;
        std::size_t kept = 0;
        for (std::uint32_t ia = a0; ia < a1; ++ia) {
          const std::uint32_t i = items_[ia];
          const T sx = s[i][0], sy = s[i][1], sz = s[i][2];
          for (std::uint32_t jb = (b == a) ? ia + 1 : b0; jb < b1; ++jb) {
            const std::uint32_t j = items_[jb];
            T dx = sx - s[j][0], dy = sy - s[j][1], dz = sz - s[j][2];
            dx -= detail::round_small(dx);
            dy -= detail::round_small(dy);
            dz -= detail::round_small(dz);
            dst[kept] = index_pair{std::min(i, j), std::max(i, j)};
            kept += c.to_real_fast(vec3<T>(dx, dy, dz)).squaredNorm() < rc2 ? 1 : 0;
          }
        }
        out.resize(base + kept);
      }
    }
  }

  void bin(const particles<T>& p, const triclinic_cell<T>& c, T rc) {
    const std::size_t n = p.size();
    // Cap the bin count at ~ N so very dilute cells do not allocate huge empty grids.
    for (int k = 0; k < 3; ++k) {
      const T w = c.width(k);
      nb_[static_cast<std::size_t>(k)] = std::max(1, static_cast<int>(std::floor(w / rc)));
    }
    while (static_cast<std::size_t>(nb_[0]) * nb_[1] * nb_[2] > 2 * n + 27) {
      auto it = std::max_element(nb_.begin(), nb_.end());
      *it = std::max(1, *it / 2);
    }
    const auto nbins = static_cast<std::size_t>(nb_[0] * nb_[1] * nb_[2]);
    detail::assign_grow(start_, nbins + 1, 0u);
    bin_of_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      int idx[3];
      for (int k = 0; k < 3; ++k) {
        const int nbk = nb_[static_cast<std::size_t>(k)];
        idx[k] = std::clamp(static_cast<int>(p.s[i][k] * T(nbk)), 0, nbk - 1);
      }
      const auto b = static_cast<std::uint32_t>(idx[0] + nb_[0] * (idx[1] + nb_[1] * idx[2]));
      bin_of_[i] = b;
      ++start_[b + 1];
    }
    for (std::size_t b = 0; b < nbins; ++b)
      start_[b + 1] += start_[b];
    items_.resize(n);
    detail::assign_grow(fill_, start_.size(), 0u); // (a copy would grow to exactly the size)
    std::copy(start_.begin(), start_.end(), fill_.begin());
    for (std::size_t i = 0; i < n; ++i)
      items_[fill_[bin_of_[i]]++] = static_cast<std::uint32_t>(i);
  }

  std::array<int, 3> nb_{1, 1, 1};
  std::vector<std::uint32_t> start_, fill_, items_, bin_of_;
  std::vector<pair_vector> parts_; ///< per thread: the pairs of its bins
};

} // namespace detail

template <scalar T = double>
class linked_cells {
public:
  using scalar_type = T;
  static constexpr const char* name = "linked_cells";

  /// Optional (see neighbour/concepts.hpp): threads for the build (OpenMP; the list is the same
  /// for every count).
  void set_threads(unsigned threads) noexcept { threads_ = std::max(1u, threads); }

  bool update(const particles<T>& p, const triclinic_cell<T>& c, T cutoff, bool /*force*/,
              pair_vector& out) {
    binning_.build_pairs(p, c, cutoff, out, threads_);
    ++rebuilds_;
    return true;
  }
  [[nodiscard]] std::size_t rebuild_count() const noexcept { return rebuilds_; }
  /// Optional (see neighbour/concepts.hpp): the build count (the list is rebuilt every step).
  void save_state(state_record<T>& rec) const {
    rec.put_ints("linked_cells.builds", 1, {rebuilds_});
  }
  void load_state(const state_record<T>& rec, std::size_t /*n*/) {
    rebuilds_ = static_cast<std::size_t>(rec.count("linked_cells.builds"));
  }
  [[nodiscard]] T skin() const noexcept { return T(0); }

private:
  detail::cell_binning<T> binning_;
  std::size_t rebuilds_ = 0;
  unsigned threads_ = 1;
};

static_assert(threaded_build<linked_cells<double>> && !motion_bounded<linked_cells<double>> &&
              !slot_tracking<linked_cells<double>>);

} // namespace gdem
