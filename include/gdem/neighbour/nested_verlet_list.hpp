// gdem/neighbour/nested_verlet_list.hpp — a two-level Verlet list: an outer list with the usual
// skin, rebuilt rarely by linked cells, and a thin inner list filtered from it, which is what the
// force loop reads.
//
// In a dense granular packing most pairs within r_c + skin do not touch (at phi = 0.58 and skin
// 0.2, about 1.1 touching pairs per particle out of 5.3 listed), and the force loop pays for each
// of them every step. The inner list keeps the pairs with |r_ij| < min(r_c, R_i + R_j + m) + s_in
// (s_in = inner_skin, per-pair radii; m = max(0, r_c - 2 max R), a contact law's reach beyond
// contact) taken from the outer list; it is refiltered when the
// displacement criterion of verlet_list.hpp with skin s_in trips, which costs one pass over the
// outer list (no binning). At that moment the outer list is itself rebuilt if it may miss a pair
// now closer than r_c + s_in, i.e. when
//   2 max_i |H_b ds_i| + ||H H_b^-1 - I||_2 (r_c + skin) > skin - s_in
// (positions and cell since the outer build). Validity: a pair left out of the inner list was at
// least min(r_c, R_i + R_j + m) + s_in apart at the filtering, and the inner criterion guarantees
// that no such pair has come closer than min(r_c, R_i + R_j + m) since. The list therefore holds
// every pair with |r_ij| < min(r_c, R_i + R_j + m): with the simulation's cutoff (twice the
// largest radius plus the law's reach) every interacting pair, and no pair farther apart than
// that plus s_in.
//
// `update` returns true whenever the inner list changes (the simulation then remaps histories);
// rebuild_count() counts the outer builds (binning), inner_rebuild_count() the refilterings.
#pragma once

#include "gdem/detail/parallel.hpp"
#include "gdem/neighbour/verlet_list.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

namespace gdem {

template <scalar T = double>
class nested_verlet_list {
public:
  using scalar_type = T;
  static constexpr const char* name = "nested_verlet_list";

  /// `skin`: the outer list's skin [a]; `inner_skin`: the inner list's, in [0, skin] [a].
  explicit nested_verlet_list(T skin = T(0.2), T inner_skin = T(0.02))
      : skin_(skin), inner_skin_(inner_skin) {
    detail::require(skin >= T(0), "neighbour.skin", "must be >= 0");
    detail::require(inner_skin >= T(0) && inner_skin <= skin, "neighbour.inner_skin",
                    "must be in [0, neighbour.skin]");
  }

  /// Optional (see neighbour/concepts.hpp): every particle moved by at most `ds` (reduced
  /// coordinates) since the previous update; lets the rebuild tests skip their O(N) pass.
  void note_motion(T ds) noexcept {
    inner_ref_.add_motion(ds);
    outer_ref_.add_motion(ds);
    noted_ = true;
  }

  bool update(const particles<T>& p, const triclinic_cell<T>& c, T cutoff, bool force,
              pair_vector& out) {
    if (!noted_) {
      inner_ref_.forget_motion();
      outer_ref_.forget_motion();
    }
    noted_ = false;
    const bool fresh = force || !built_ || p.size() != outer_ref_.size();
    if (!fresh && !inner_ref_.exceeded(p, c, cutoff + inner_skin_, inner_skin_))
      return false;
    const bool outer = fresh || outer_ref_.exceeded(p, c, cutoff + skin_, skin_ - inner_skin_);
    if (outer) {
      binning_.build_pairs(p, c, cutoff + skin_, outer_, threads_);
      // Grouped by first index, so that every filtered inner list is too (the simulation then
      // needs no sort at each refiltering).
      detail::group_by_first(outer_, p.size(), scratch_, start_, fill_);
      outer_ref_.record(p, c);
      built_ = true;
      ++rebuilds_;
    }
    inner_idx_.swap(previous_idx_);
    filter(p, c, cutoff, out);
    // Where each new inner pair was in the previous inner list (both are subsequences of the same
    // outer list, in its order: one merge).
    slots_valid_ = !outer;
    if (slots_valid_) {
      slots_.resize(inner_idx_.size());
      std::size_t q = 0;
      for (std::size_t k = 0; k < inner_idx_.size(); ++k) {
        while (q < previous_idx_.size() && previous_idx_[q] < inner_idx_[k])
          ++q;
        slots_[k] = q < previous_idx_.size() && previous_idx_[q] == inner_idx_[k]
                        ? static_cast<std::uint32_t>(q)
                        : std::numeric_limits<std::uint32_t>::max();
      }
    }
    inner_ref_.record(p, c);
    ++inner_rebuilds_;
    return true;
  }

  /// Optional (see neighbour/concepts.hpp): after an update that refiltered the same outer list,
  /// the slot of each pair in the previous list (or UINT32_MAX for a new pair); otherwise null.
  [[nodiscard]] const std::vector<std::uint32_t>* previous_slots() const noexcept {
    return slots_valid_ ? &slots_ : nullptr;
  }

  /// Optional (see neighbour/concepts.hpp): threads for the outer build and the refiltering
  /// (OpenMP; both lists are the same for every count).
  void set_threads(unsigned threads) noexcept { threads_ = std::max(1u, threads); }

  /// Outer builds (binning), forced ones included.
  [[nodiscard]] std::size_t rebuild_count() const noexcept { return rebuilds_; }
  /// Inner refilterings (each outer build is followed by one).
  [[nodiscard]] std::size_t inner_rebuild_count() const noexcept { return inner_rebuilds_; }
  /// O(N) displacement passes of the two rebuild tests (the declared motion spared the others).
  [[nodiscard]] std::size_t displacement_tests() const noexcept {
    return inner_ref_.measured_count() + outer_ref_.measured_count();
  }
  /// The outer skin (what bounds the cell width: binning uses r_c + skin).
  [[nodiscard]] T skin() const noexcept { return skin_; }
  [[nodiscard]] T inner_skin() const noexcept { return inner_skin_; }
  /// The outer list (every pair within r_c + skin at its build).
  [[nodiscard]] const pair_vector& outer_pairs() const noexcept { return outer_; }

  /// Optional (see neighbour/concepts.hpp): both lists and both build references, exactly.
  void save_state(state_record<T>& rec) const {
    rec.put_ints("nested.builds", 1, {rebuilds_, inner_rebuilds_, built_ ? 1u : 0u});
    std::vector<std::uint64_t> outer(2 * outer_.size());
    for (std::size_t k = 0; k < outer_.size(); ++k) {
      outer[2 * k] = outer_[k].i;
      outer[2 * k + 1] = outer_[k].j;
    }
    rec.put_ints("nested.outer_pairs", 2, std::move(outer));
    rec.put_ints("nested.inner_index", 1,
                 std::vector<std::uint64_t>(inner_idx_.begin(), inner_idx_.end()));
    outer_ref_.save(rec, "nested.outer_reference");
    inner_ref_.save(rec, "nested.inner_reference");
  }
  void load_state(const state_record<T>& rec, std::size_t n) {
    const auto& b = rec.ints("nested.builds", 1, 3);
    rebuilds_ = static_cast<std::size_t>(b[0]);
    inner_rebuilds_ = static_cast<std::size_t>(b[1]);
    built_ = b[2] != 0;
    noted_ = slots_valid_ = false;
    const auto& outer = rec.ints("nested.outer_pairs", 2);
    outer_.resize(outer.size() / 2);
    for (std::size_t k = 0; k < outer_.size(); ++k) {
      if (outer[2 * k] >= n || outer[2 * k + 1] >= n)
        rec.fail("nested.outer_pairs", "a slot above N - 1 = " + std::to_string(n - 1));
      outer_[k] = {static_cast<std::uint32_t>(outer[2 * k]),
                   static_cast<std::uint32_t>(outer[2 * k + 1])};
    }
    if (!detail::group_by_first(outer_, n, scratch_, start_, fill_))
      rec.fail("nested.outer_pairs", "not grouped by first slot");
    const auto& inner = rec.ints("nested.inner_index", 1);
    inner_idx_.resize(inner.size());
    for (std::size_t k = 0; k < inner.size(); ++k) {
      if (inner[k] >= outer_.size() || (k > 0 && inner[k] <= inner[k - 1]))
        rec.fail("nested.inner_index", "not increasing indices into the outer list");
      inner_idx_[k] = static_cast<std::uint32_t>(inner[k]);
    }
    outer_ref_.load(rec, "nested.outer_reference", n);
    inner_ref_.load(rec, "nested.inner_reference", n);
  }

private:
  /// The inner list: the outer pairs within reach, in outer order (their outer indices in
  /// inner_idx_). With threads, each filters a contiguous part of the outer list and the parts are
  /// joined in order (the same list).
  void filter(const particles<T>& p, const triclinic_cell<T>& c, T cutoff, pair_vector& out) {
    // Appends the outer indices in [k0, k1) of the pairs within reach. The outer list is grouped
    // by first index (start_: its rows), so each row's particle is loaded once. About half the
    // outer pairs are kept, unpredictably: every index is written and the count advances by the
    // test (no branch). Both: 0.4 of the time of a per-pair loop with push_back behind a branch
    // (docs/performance.md, "Lists"). The arithmetic is that of min_image_reduced_wrapped and
    // to_real_fast.
    // A cutoff above twice the largest radius is a contact law's reach beyond contact.
    const T beyond = std::max(T(0), cutoff - T(2) * p.max_radius());
    auto keep = [&](std::size_t k0, std::size_t k1, std::vector<std::uint32_t>& o) {
      const std::size_t base = o.size();
      o.resize(base + (k1 - k0));
      std::uint32_t* dst = o.data() + base;
      const index_pair* src = outer_.data();
      const vec3<T>* s = p.s.data();
      const T* rad = p.radius.data();
      std::size_t kept = 0;
      for (std::size_t k = k0; k < k1;) {
        const std::uint32_t i = src[k].i;
        const std::size_t e = std::min(k1, std::size_t(start_[i + 1]));
        const T sx = s[i][0], sy = s[i][1], sz = s[i][2], ri = rad[i];
        for (; k < e; ++k) {
          const std::uint32_t j = src[k].j;
          T dx = sx - s[j][0], dy = sy - s[j][1], dz = sz - s[j][2];
          dx -= detail::round_small(dx);
          dy -= detail::round_small(dy);
          dz -= detail::round_small(dz);
          const T reach = std::min(cutoff, ri + rad[j] + beyond) + inner_skin_;
          dst[kept] = static_cast<std::uint32_t>(k);
          kept += c.to_real_fast(vec3<T>(dx, dy, dz)).squaredNorm() < reach * reach ? 1 : 0;
        }
      }
      o.resize(base + kept);
    };
    const std::size_t m = outer_.size();
    detail::collect_in_order(m >= 16384 ? threads_ : 1u, m, parts_, inner_idx_, keep);
    out.resize(inner_idx_.size());
    for (std::size_t k = 0; k < inner_idx_.size(); ++k)
      out[k] = outer_[inner_idx_[k]];
  }

  T skin_, inner_skin_;
  bool built_ = false, noted_ = false;
  detail::cell_binning<T> binning_;
  detail::displacement_reference<T> outer_ref_, inner_ref_;
  pair_vector outer_, scratch_;
  std::vector<std::vector<std::uint32_t>> parts_; ///< per-thread parts of a refiltering
  std::vector<std::uint32_t> inner_idx_, previous_idx_, slots_;
  bool slots_valid_ = false;
  unsigned threads_ = 1;
  std::vector<std::uint32_t> start_, fill_;
  std::size_t rebuilds_ = 0, inner_rebuilds_ = 0;
};

static_assert(motion_bounded<nested_verlet_list<double>> &&
              threaded_build<nested_verlet_list<double>> &&
              slot_tracking<nested_verlet_list<double>> && restartable<nested_verlet_list<double>>);

} // namespace gdem
