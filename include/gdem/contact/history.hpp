// gdem/contact/history.hpp — per-contact history beside the neighbour list.
//
// Histories live in list order (one slot per listed pair), so the force loop reads and writes them
// sequentially with no look-up. The history belongs to the unordered pair of particle *ids*
// (docs/theory.md §2): at a rebuild the active histories are saved in a canonical orientation
// (lower id first; reversed when the pair was evaluated the other way round) into a compressed
// table indexed by the lower id, then copied into the new list's slots, reversed where the new list
// orders the pair the other way. The cost is O(N + contacts) per rebuild and nothing per step;
// histories survive rebuilds, flips and particle reordering.
#pragma once

#include "gdem/contact/concepts.hpp"
#include "gdem/core/pair_list.hpp"

#include <algorithm>
#include <concepts>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

namespace gdem {

/// The history of one contact by particle ids, in the canonical orientation: a < b, and h as
/// the pair (a, b) sees it (Law::reversed gives the (b, a) view). The exchange format of
/// checkpoints (io/checkpoint.hpp) and of simulation::contact_histories().
template <class H>
struct id_history {
  particle_id a = 0, b = 0;
  H h{};
};

/// A history type that says how a checkpoint keeps it: `checkpoint_reals` reals, written by
/// to_reals and read back by from_reals (docs/contact_laws.md, "Histories in checkpoints").
template <class H, class T>
concept history_with_reals = requires(const H& h, T* out, const T* in) {
  { H::checkpoint_reals } -> std::convertible_to<std::size_t>;
  h.to_reals(out);
  { H::from_reals(in) } -> std::same_as<H>;
};

/// How the exact continuation keeps a history of type H as `size` reals of T: none for an empty
/// type, the coefficients of an Eigen vector, the members of a history_with_reals, else the
/// bytes of a trivially copyable struct of T. Specialise it for a type none of these fits.
template <class H, class T>
struct history_codec {
  static constexpr std::size_t size = [] {
    if constexpr (std::is_empty_v<H>)
      return std::size_t(0);
    else if constexpr (history_with_reals<H, T>)
      return std::size_t(H::checkpoint_reals);
    else if constexpr (requires { H::SizeAtCompileTime; })
      return static_cast<std::size_t>(H::SizeAtCompileTime);
    else {
      static_assert(std::is_trivially_copyable_v<H> && std::is_standard_layout_v<H> &&
                        sizeof(H) % sizeof(T) == 0,
                    "a contact history is checkpointed as a plain struct of the law's scalar "
                    "type, unless it models history_with_reals or history_codec is specialised");
      return sizeof(H) / sizeof(T);
    }
  }();
  static void put(const H& h, T* out) {
    if constexpr (size == 0)
      (void)h, (void)out;
    else if constexpr (history_with_reals<H, T>)
      h.to_reals(out);
    else if constexpr (requires { H::SizeAtCompileTime; })
      for (std::size_t k = 0; k < size; ++k)
        out[k] = h[static_cast<Eigen::Index>(k)];
    else
      std::memcpy(static_cast<void*>(out), static_cast<const void*>(&h), sizeof(T) * size);
  }
  static H get(const T* in) {
    H h{};
    if constexpr (size == 0)
      (void)in;
    else if constexpr (history_with_reals<H, T>)
      h = H::from_reals(in);
    else if constexpr (requires { H::SizeAtCompileTime; })
      for (std::size_t k = 0; k < size; ++k)
        h[static_cast<Eigen::Index>(k)] = in[k];
    else
      std::memcpy(static_cast<void*>(&h), static_cast<const void*>(in), sizeof(T) * size);
    return h;
  }
};

template <class Law>
class contact_history {
public:
  using history_type = typename Law::history_type;

  [[nodiscard]] std::vector<history_type>& values() noexcept { return h_; }
  [[nodiscard]] const std::vector<history_type>& values() const noexcept { return h_; }

  /// Save the active histories of `pairs` (indices into `ids`) by particle id.
  void save(const pair_vector& pairs, const std::vector<particle_id>& ids) {
    if constexpr (!Law::has_history) {
      (void)pairs, (void)ids;
    } else {
      particle_id max_id = 0;
      for (auto id : ids)
        max_id = std::max(max_id, id);
      start_.assign(static_cast<std::size_t>(max_id) + 2, 0);
      std::size_t active = 0;
      for (std::size_t k = 0; k < pairs.size() && k < h_.size(); ++k)
        if (Law::is_active(h_[k])) {
          const particle_id a = std::min(ids[pairs[k].i], ids[pairs[k].j]);
          ++start_[static_cast<std::size_t>(a) + 1];
          ++active;
        }
      for (std::size_t a = 0; a + 1 < start_.size(); ++a)
        start_[a + 1] += start_[a];
      partner_.resize(active);
      saved_.resize(active);
      fill_.assign(start_.begin(), start_.end());
      auto& fill = fill_;
      for (std::size_t k = 0; k < pairs.size() && k < h_.size(); ++k)
        if (Law::is_active(h_[k])) {
          const particle_id idi = ids[pairs[k].i], idj = ids[pairs[k].j];
          const bool canonical = idi < idj;
          const particle_id a = canonical ? idi : idj;
          const std::size_t slot = fill[a]++;
          partner_[slot] = canonical ? idj : idi;
          saved_[slot] = canonical ? h_[k] : Law::reversed(h_[k]);
        }
      have_saved_ = true;
    }
  }

  /// The active histories of `pairs` (indices into `ids`) by particle id, canonical orientation,
  /// sorted by (a, b). Appends to `out` after clearing it.
  void active(const pair_vector& pairs, const std::vector<particle_id>& ids,
              std::vector<id_history<history_type>>& out) const {
    out.clear();
    if constexpr (Law::has_history) {
      for (std::size_t k = 0; k < pairs.size() && k < h_.size(); ++k)
        if (Law::is_active(h_[k])) {
          const particle_id idi = ids[pairs[k].i], idj = ids[pairs[k].j];
          const bool canonical = idi < idj;
          out.push_back({canonical ? idi : idj, canonical ? idj : idi,
                         canonical ? h_[k] : Law::reversed(h_[k])});
        }
      std::sort(out.begin(), out.end(),
                [](const auto& x, const auto& y) { return x.a != y.a ? x.a < y.a : x.b < y.b; });
    } else {
      (void)pairs, (void)ids;
    }
  }

  /// Replace the saved table by `given` (canonical orientation, a < b; any order), as if it had
  /// been saved from a list: the next restore() gives these histories to the listed pairs.
  /// Ids above `max_id`, a >= b and a pair given twice are errors (parameter_error
  /// "contact_histories"), after which no table is kept (the next rebuild saves its own).
  void load(const std::vector<id_history<history_type>>& given, particle_id max_id) {
    if constexpr (Law::has_history) {
      have_saved_ = false; // until the table is complete
      start_.assign(static_cast<std::size_t>(max_id) + 2, 0);
      for (const auto& c : given) {
        detail::require(c.a < c.b && c.b <= max_id, "contact_histories",
                        "each contact needs particle ids a < b, both of particles present");
        ++start_[static_cast<std::size_t>(c.a) + 1];
      }
      for (std::size_t a = 0; a + 1 < start_.size(); ++a)
        start_[a + 1] += start_[a];
      partner_.resize(given.size());
      saved_.resize(given.size());
      fill_.assign(start_.begin(), start_.end());
      for (const auto& c : given) {
        const std::size_t slot = fill_[c.a]++;
        partner_[slot] = c.b;
        saved_[slot] = c.h;
      }
      for (std::size_t a = 0; a + 1 < start_.size(); ++a)
        for (std::size_t q = start_[a]; q < start_[a + 1]; ++q)
          for (std::size_t r = start_[a]; r < q; ++r)
            detail::require(partner_[q] != partner_[r], "contact_histories",
                            "each pair of particle ids may appear once");
      have_saved_ = true;
    } else {
      (void)given, (void)max_id;
    }
  }

  /// Resize to `pairs` and restore saved histories (zero for new contacts).
  void restore(const pair_vector& pairs, const std::vector<particle_id>& ids) {
    detail::assign_grow(h_, pairs.size(), zero());
    if constexpr (Law::has_history) {
      if (!have_saved_)
        return;
      for (std::size_t k = 0; k < pairs.size(); ++k) {
        const particle_id idi = ids[pairs[k].i], idj = ids[pairs[k].j];
        const bool canonical = idi < idj;
        const particle_id a = canonical ? idi : idj, b = canonical ? idj : idi;
        if (static_cast<std::size_t>(a) + 1 >= start_.size())
          continue;
        for (std::size_t q = start_[a]; q < start_[a + 1]; ++q)
          if (partner_[q] == b) {
            h_[k] = canonical ? saved_[q] : Law::reversed(saved_[q]);
            break;
          }
      }
    }
  }

  /// Histories of a new list whose pair k was pair from[k] of the previous list (same
  /// orientation), or is new (from[k] >= the previous size: zero). For strategies that know
  /// where their pairs were (a nested list's refiltering): O(pairs), no id lookups.
  void remap(const std::vector<std::uint32_t>& from) {
    if constexpr (Law::has_history) {
      remapped_.resize(from.size());
      const std::size_t old = h_.size();
      for (std::size_t k = 0; k < from.size(); ++k)
        remapped_[k] = from[k] < old ? h_[from[k]] : zero();
      h_.swap(remapped_);
    } else {
      detail::assign_grow(h_, from.size(), zero());
    }
  }

  /// Number of pairs with an active history.
  [[nodiscard]] std::size_t active_count() const {
    std::size_t n = 0;
    for (const auto& h : h_)
      n += Law::is_active(h) ? 1 : 0;
    return n;
  }

  /// The history of a fresh contact.
  static history_type zero() {
    if constexpr (requires { history_type::Zero(); })
      return history_type::Zero();
    else
      return history_type{};
  }

private:
  std::vector<history_type> h_;
  std::vector<std::size_t> start_, fill_;
  std::vector<particle_id> partner_;
  std::vector<history_type> saved_, remapped_;
  bool have_saved_ = false;
};

} // namespace gdem
