// gdem/integrate/detail/spatial_sort.hpp — when to sort the particles spatially, and the order.
//
// Sorting keeps partners close in memory. It is due every `sort_every` neighbour-list builds as
// the strategy's rebuild_count() counts them (the first build sorts); the order is by bin of
// width >= the list cutoff, z then y then x, stable within a bin. This returns an order; the
// simulation applies it (simulation::reorder).
#pragma once

#include "gdem/core/cell.hpp"
#include "gdem/core/particles.hpp"
#include "gdem/core/state_record.hpp"
#include "gdem/core/types.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace gdem::detail {

class spatial_sort {
public:
  /// Sort at the next build (as on construction and on a restart).
  void sort_at_next_build(std::size_t sort_every) noexcept {
    if (sort_every > 0)
      builds_since_sort_ = sort_every - 1;
  }

  /// After a list update (`changed`: the list changed; `builds`: the strategy's rebuild_count()):
  /// whether to sort now.
  bool due(std::size_t sort_every, bool changed, std::size_t builds) noexcept {
    const bool new_build = changed && builds != builds_seen_;
    builds_seen_ = builds;
    if (sort_every > 0 && new_build && ++builds_since_sort_ >= sort_every) {
      builds_since_sort_ = 0;
      return true;
    }
    return false;
  }

  /// The order by linked-cell bin of width rc (z, then y, then x) from a stable counting sort:
  /// new slot k holds old particle order[k]. Null when the system is too dilute to matter.
  template <scalar T>
  const std::vector<std::size_t>* order(const particles<T>& p, const triclinic_cell<T>& cell,
                                        T rc) {
    const std::size_t n = p.size();
    int nb[3];
    for (int k = 0; k < 3; ++k)
      nb[k] = std::max(1, static_cast<int>(std::floor(cell.width(k) / rc)));
    const std::size_t nbins = static_cast<std::size_t>(nb[0]) * nb[1] * nb[2];
    if (nbins > 4 * n + 64)
      return nullptr;
    std::vector<std::uint32_t>& key = key_; // scratch kept across sorts
    std::vector<std::uint32_t>& start = start_;
    key.resize(n);
    detail::assign_grow(start, nbins + 1, 0u);
    for (std::size_t i = 0; i < n; ++i) {
      int b[3];
      for (int k = 0; k < 3; ++k)
        b[k] = std::clamp(static_cast<int>(p.s[i][k] * T(nb[k])), 0, nb[k] - 1);
      key[i] = static_cast<std::uint32_t>(b[0] + nb[0] * (b[1] + nb[1] * b[2]));
      ++start[key[i] + 1];
    }
    for (std::size_t b = 0; b < nbins; ++b)
      start[b + 1] += start[b];
    order_.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      order_[start[key[i]]++] = i;
    return &order_;
  }

  /// Reorder the particles (new slot k holds old particle order[k]) and renumber the pair list
  /// (pair_state::renumber); parameter_error("reorder.order") unless `order` is a permutation.
  template <scalar T, class Pairs>
  void apply(const std::vector<std::size_t>& order, particles<T>& p, Pairs& pairs) {
    const std::size_t n = p.size();
    detail::require(order.size() == n, "reorder.order", "must be a permutation of the slots");
    std::vector<std::uint32_t>& slot = slot_; // scratch: a sort allocates nothing
    slot.assign(n, static_cast<std::uint32_t>(n));
    for (std::size_t k = 0; k < n; ++k) {
      detail::require(order[k] < n && slot[order[k]] == n, "reorder.order",
                      "must be a permutation of the slots");
      slot[order[k]] = static_cast<std::uint32_t>(k);
    }
    p.permute(order, seen_);
    pairs.renumber(slot);
  }

  /// The counters (exact continuation).
  template <scalar T>
  void save(state_record<T>& rec) const {
    rec.put_ints("sort.counters", 1, {builds_since_sort_, builds_seen_});
  }
  template <scalar T>
  void load(const state_record<T>& rec) {
    const auto& c = rec.ints("sort.counters", 1, 2);
    builds_since_sort_ = static_cast<std::size_t>(c[0]);
    builds_seen_ = static_cast<std::size_t>(c[1]);
  }

private:
  std::size_t builds_since_sort_ = 0;
  std::size_t builds_seen_ = std::size_t(-1); ///< the strategy's rebuild_count() at the last update
  std::vector<std::uint32_t> key_, start_;
  std::vector<std::size_t> order_;
  std::vector<std::uint32_t> slot_; ///< scratch of apply
  std::vector<std::uint8_t> seen_;
};

} // namespace gdem::detail
