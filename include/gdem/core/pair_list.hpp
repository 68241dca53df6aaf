// gdem/core/pair_list.hpp — the half pair list shared by the neighbour strategies (which fill
// it), the contact histories (one slot per listed pair) and the force pass: each unordered pair
// of particle indices once, and its row index (pairs grouped by first index).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace gdem {

struct index_pair {
  std::uint32_t i, j;
  friend constexpr bool operator==(index_pair, index_pair) noexcept = default;
};

using pair_vector = std::vector<index_pair>;

namespace detail {
/// True if the pairs' first indices never decrease.
[[nodiscard]] inline bool grouped_by_first(const pair_vector& pairs) noexcept {
  unsigned grouped = 1; // one pass without an early exit (the common answer is yes)
  for (std::size_t k = 1; k < pairs.size(); ++k)
    grouped &= pairs[k - 1].i <= pairs[k].i ? 1u : 0u;
  return grouped != 0;
}

/// True if every pair has i < j.
[[nodiscard]] inline bool rows_ordered(const pair_vector& pairs) noexcept {
  unsigned ordered = 1;
  for (const auto& pr : pairs)
    ordered &= pr.i < pr.j ? 1u : 0u;
  return ordered != 0;
}

/// Group `pairs` by first index (n particles) with a stable counting sort through `scratch`
/// (`fill` is workspace); afterwards row i is pairs[row[i], row[i + 1]). Returns true if the
/// pairs were grouped already (then they are left as they are). Index: the row starts' type
/// (32 bits hold every list the force pass can index).
template <class Index>
bool group_by_first(pair_vector& pairs, std::size_t n, pair_vector& scratch,
                    std::vector<Index>& row, std::vector<Index>& fill) {
  row.assign(n + 1, 0);
  unsigned grouped = 1; // counted and checked in one pass
  std::uint32_t previous = 0;
  for (const auto& pr : pairs) {
    ++row[pr.i + 1];
    grouped &= previous <= pr.i ? 1u : 0u;
    previous = pr.i;
  }
  for (std::size_t i = 0; i < n; ++i)
    row[i + 1] += row[i];
  if (grouped != 0)
    return true;
  scratch.resize(pairs.size());
  fill.assign(row.begin(), row.end() - 1);
  for (const auto& pr : pairs)
    scratch[fill[pr.i]++] = pr;
  pairs.swap(scratch);
  return false;
}

} // namespace detail

} // namespace gdem
