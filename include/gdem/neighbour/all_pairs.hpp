// gdem/neighbour/all_pairs.hpp — O(N^2) reference neighbour strategy.
//
// Rebuilds every step from all N(N-1)/2 pairs, keeping those with minimum-image distance below the
// contact cutoff. The reference the other strategies are tested against; use it only for small N.
#pragma once

#include "gdem/neighbour/concepts.hpp"

namespace gdem {

template <scalar T = double>
class all_pairs {
public:
  using scalar_type = T;
  static constexpr const char* name = "all_pairs";

  bool update(const particles<T>& p, const triclinic_cell<T>& c, T cutoff, bool /*force*/,
              pair_vector& out) {
    out.clear();
    const T rc2 = cutoff * cutoff;
    const auto n = static_cast<std::uint32_t>(p.size());
    for (std::uint32_t i = 0; i < n; ++i)
      for (std::uint32_t j = i + 1; j < n; ++j)
        if (c.min_image(p.s[i], p.s[j]).squaredNorm() < rc2)
          out.push_back({i, j});
    ++rebuilds_;
    return true;
  }
  [[nodiscard]] std::size_t rebuild_count() const noexcept { return rebuilds_; }
  /// Optional (see neighbour/concepts.hpp): the build count (the list is rebuilt every step).
  void save_state(state_record<T>& rec) const { rec.put_ints("all_pairs.builds", 1, {rebuilds_}); }
  void load_state(const state_record<T>& rec, std::size_t /*n*/) {
    rebuilds_ = static_cast<std::size_t>(rec.count("all_pairs.builds"));
  }
  [[nodiscard]] T skin() const noexcept { return T(0); }

private:
  std::size_t rebuilds_ = 0;
};

static_assert(neighbour_strategy<all_pairs<double>> && !motion_bounded<all_pairs<double>> &&
              !threaded_build<all_pairs<double>> && !slot_tracking<all_pairs<double>>);

} // namespace gdem
