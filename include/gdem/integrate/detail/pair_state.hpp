// gdem/integrate/detail/pair_state.hpp — the pair list with its contact histories and touched
// flags, and the one owner of their invariant: pairs()[k], history()[k] and touched()[k]
// describe the same pair; touched[k] == 0 implies a zero history (vector histories); rows()
// indexes the pairs grouped by first index.
//
// `update` talks to the neighbour strategy (note_motion, update, previous_slots) and carries the
// histories and flags to a new list together: by slot when the strategy can say where each pair
// was, by particle id otherwise. `renumber` serves a reordering of the particles, `give` a
// restart from histories by id, `save`/`load` an exact restart (the list in its order). It knows
// nothing about threads.
#pragma once

#include "gdem/contact/concepts.hpp"
#include "gdem/contact/history.hpp"
#include "gdem/core/cell.hpp"
#include "gdem/core/pair_list.hpp"
#include "gdem/core/particles.hpp"
#include "gdem/core/state_record.hpp"
#include "gdem/detail/timing.hpp"
#include "gdem/neighbour/concepts.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

namespace gdem::detail {

/// Reals per contact history in a checkpoint (history_codec, contact/history.hpp).
template <class H, class T>
constexpr std::size_t history_components() {
  return history_codec<H, T>::size;
}

template <contact_law Law>
class pair_state {
public:
  using T = typename Law::scalar_type;
  using history_type = typename Law::history_type;

  [[nodiscard]] const pair_vector& pairs() const noexcept { return pairs_; }
  [[nodiscard]] const contact_history<Law>& history() const noexcept { return history_; }
  [[nodiscard]] const std::vector<std::uint32_t>& rows() const noexcept { return row_; }
  /// Every list pair has i < j (a particle's rows come last).
  [[nodiscard]] bool rows_ordered() const noexcept { return rows_ordered_; }
  [[nodiscard]] history_type* history_data() noexcept { return history_.values().data(); }
  [[nodiscard]] std::uint8_t* touched_data() noexcept { return touched_.data(); }

  /// Ask the strategy for the list (after `note_motion(sqrt(max motion))` when `motion` is not
  /// null and the strategy bounds motion); carry histories and flags to a rebuilt list. Returns
  /// true if the list changed. `lists_timer` receives the strategy's own update time.
  template <neighbour_strategy Neighbour>
  bool update(Neighbour& nb, const particles<T>& p, const triclinic_cell<T>& cell, T cutoff,
              bool force, const std::vector<T>* motion, double* lists_timer) {
    if constexpr (motion_bounded<Neighbour>) {
      if (motion) {
        T m = 0;
        for (const T x : *motion)
          m = std::max(m, x);
        nb.note_motion(std::sqrt(m));
      }
    }
    bool rebuilt = false;
    {
      const detail::scoped_timer t_lists(lists_timer);
      rebuilt = nb.update(p, cell, cutoff, force, scratch_pairs_);
    }
    if (rebuilt) {
      // A strategy that knows where its new pairs were in its previous list (a nested list's
      // refiltering) lets the histories move by slot; otherwise they are matched by particle id.
      // Slots apply only while neither list was regrouped here (both in the strategy's order).
      const std::vector<std::uint32_t>* from = nullptr;
      if constexpr (slot_tracking<Neighbour>)
        from = list_in_strategy_order_ && !histories_given_ ? nb.previous_slots() : nullptr;
      const bool by_slot = from != nullptr && from->size() == scratch_pairs_.size() &&
                           detail::grouped_by_first(scratch_pairs_);
      if (!by_slot && !histories_given_) // given histories (a restart) replace the current ones
        history_.save(pairs_, p.id);
      histories_given_ = false;
      pairs_.swap(scratch_pairs_);
      list_in_strategy_order_ = group_pairs(p.size());
      if (by_slot) {
        history_.remap(*from);
        remap_touched(*from); // the flags move with the springs
      } else {
        history_.restore(pairs_, p.id);
        touched_valid_ = false; // rebuilt by sync_touched before the kernel reads them
      }
    }
    return rebuilt;
  }

  /// The particles were reordered: slot[old] is each particle's new slot. The list keeps its
  /// pairs (renumbered) until the next update, which matches histories by id.
  void renumber(const std::vector<std::uint32_t>& slot) {
    for (auto& pr : pairs_)
      pr = {slot[pr.i], slot[pr.j]};
    list_in_strategy_order_ = false;
  }

  /// Load given histories (a restart): the next update rebuilds the list from them by id.
  void give(const std::vector<id_history<history_type>>& h, particle_id max_id) {
    history_.load(h, max_id);
    histories_given_ = Law::has_history;
  }
  /// After the force pass that consumed given histories: set the springs to exactly the given
  /// ones again (that pass may have re-capped sliding springs).
  void restore_given(const std::vector<id_history<history_type>>& h, particle_id max_id,
                     const std::vector<particle_id>& ids) {
    histories_given_ = false; // consumed (also by a strategy that did not rebuild)
    if constexpr (Law::has_history) {
      history_.load(h, max_id);
      history_.restore(pairs_, ids);
      touched_valid_ = false;
    }
  }

  /// The active histories by particle id (see contact_history::active).
  void active(const std::vector<particle_id>& ids,
              std::vector<id_history<history_type>>& out) const {
    history_.active(pairs_, ids, out);
  }

  /// touched from the histories (a nonzero history: touched), after the list or the histories
  /// changed other than by the force kernel.
  void sync_touched() {
    if constexpr (std::same_as<history_type, vec3<T>>) {
      const auto& h = history_.values();
      if (touched_valid_ && touched_.size() == h.size())
        return;
      touched_.resize(h.size());
      for (std::size_t k = 0; k < h.size(); ++k)
        touched_[k] = static_cast<std::uint8_t>(int{h[k][0] != T(0)} | int{h[k][1] != T(0)} |
                                                int{h[k][2] != T(0)});
      touched_valid_ = true;
    }
  }

  /// The list in its order with its histories, touched flags and rows (exact continuation).
  void save(state_record<T>& rec) const {
    constexpr std::size_t hc = history_components<history_type, T>();
    std::vector<std::uint64_t> list(2 * pairs_.size());
    for (std::size_t k = 0; k < pairs_.size(); ++k) {
      list[2 * k] = pairs_[k].i;
      list[2 * k + 1] = pairs_[k].j;
    }
    rec.put_ints("pairs.list", 2, std::move(list));
    if constexpr (hc > 0) {
      const auto& h = history_.values();
      std::vector<T> v(hc * h.size());
      for (std::size_t k = 0; k < h.size(); ++k)
        history_codec<history_type, T>::put(h[k], &v[hc * k]);
      rec.put("pairs.history", hc, std::move(v));
    }
    rec.put_ints("pairs.touched", 1, std::vector<std::uint64_t>(touched_.begin(), touched_.end()));
    rec.put_ints("pairs.rows", 1, std::vector<std::uint64_t>(row_.begin(), row_.end()));
    rec.put_ints(
        "pairs.flags", 1,
        {touched_valid_ ? 1u : 0u, list_in_strategy_order_ ? 1u : 0u, rows_ordered_ ? 1u : 0u});
  }
  void load(const state_record<T>& rec, std::size_t n) {
    constexpr std::size_t hc = history_components<history_type, T>();
    const auto& list = rec.ints("pairs.list", 2);
    const std::size_t m = list.size() / 2;
    pairs_.resize(m);
    for (std::size_t k = 0; k < m; ++k) {
      if (list[2 * k] >= n || list[2 * k + 1] >= n || list[2 * k] == list[2 * k + 1])
        rec.fail("pairs.list", "slots must be distinct and below N = " + std::to_string(n));
      pairs_[k] = {static_cast<std::uint32_t>(list[2 * k]),
                   static_cast<std::uint32_t>(list[2 * k + 1])};
    }
    history_.values().assign(m, contact_history<Law>::zero());
    if constexpr (hc > 0) {
      const auto& v = rec.reals("pairs.history", hc, m);
      for (std::size_t k = 0; k < m; ++k)
        history_.values()[k] = history_codec<history_type, T>::get(&v[hc * k]);
    }
    const auto& touched = rec.ints("pairs.touched", 1);
    touched_.assign(touched.begin(), touched.end());
    const auto& rows = rec.ints("pairs.rows", 1, n + 1);
    row_.assign(rows.begin(), rows.end());
    for (std::size_t i = 0; i < n; ++i)
      if (row_[i] > row_[i + 1] || row_[n] != m)
        rec.fail("pairs.rows", "not the row starts of the list");
    const auto& flags = rec.ints("pairs.flags", 1, 3);
    touched_valid_ = flags[0] != 0 && touched_.size() == m;
    list_in_strategy_order_ = flags[1] != 0;
    rows_ordered_ = flags[2] != 0;
    histories_given_ = false;
  }

private:
  /// Group the pair list by its first index (stable counting sort) and fill row_; returns true
  /// if the list was grouped already (left as it is).
  bool group_pairs(std::size_t n) {
    const bool grouped = detail::group_by_first(pairs_, n, scratch_pairs_, row_, fill_);
    rows_ordered_ = detail::rows_ordered(pairs_);
    return grouped;
  }

  /// touched for a new list whose pair k was pair from[k] of the previous one (new: from[k] past
  /// its end), as contact_history::remap moves the springs; invalid flags stay invalid.
  void remap_touched(const std::vector<std::uint32_t>& from) {
    if (!touched_valid_)
      return;
    const std::size_t old = touched_.size();
    touched_scratch_.resize(from.size());
    for (std::size_t k = 0; k < from.size(); ++k)
      touched_scratch_[k] = from[k] < old ? touched_[from[k]] : std::uint8_t(0);
    touched_.swap(touched_scratch_);
  }

  pair_vector pairs_, scratch_pairs_;
  contact_history<Law> history_;
  std::vector<std::uint32_t> row_, fill_;
  /// Per pair of pairs_: 1 if it touched at its last evaluation. 0 implies a zero history (the
  /// force kernel keeps this; sync_touched() rebuilds it from the histories after they change).
  std::vector<std::uint8_t> touched_, touched_scratch_;
  bool touched_valid_ = false;
  bool histories_given_ = false;        ///< give() loaded the table the next update restores
  bool list_in_strategy_order_ = false; ///< pairs_ is the strategy's list, not regrouped here
  bool rows_ordered_ = false;
};

} // namespace gdem::detail
