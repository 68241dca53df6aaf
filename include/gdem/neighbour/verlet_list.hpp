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
#include "gdem/core/state_record.hpp"
#include "gdem/neighbour/linked_cells.hpp"

#include <limits>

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
    h_norm_ = spectral_norm<T>(h_);
    drift_ = 0;
  }
  [[nodiscard]] std::size_t size() const noexcept { return s_.size(); }

  /// Every particle moved by at most `ds` in reduced coordinates since the last call (or the
  /// record): the bound max_i |H_b ds_i| <= ||H_b|| sum ds lets exceeded() skip its pass over
  /// the particles while 2 ||H_b|| sum ds stays within the budget.
  void add_motion(T ds) noexcept { drift_ += h_norm_ * ds; }
  /// Motion not declared by add_motion (positions set directly): no bound until the next record.
  void forget_motion() noexcept { drift_ = std::numeric_limits<T>::infinity(); }

  /// True when the list may miss a pair (the inequality above fails). When the declared motion
  /// cannot decide, the displacements are measured; if they show the list still valid, their
  /// maximum replaces the declared sum (a tighter bound, to which later motion is added), so
  /// the next steps can again skip the pass. The answer is the exact test's either way.
  [[nodiscard]] bool exceeded(const particles<T>& p, const triclinic_cell<T>& c, T r_list,
                              T margin) const {
    const T strain = spectral_norm<T>(c.h() * h_inv_ - mat3<T>::Identity());
    const T budget = margin - strain * r_list;
    if (budget <= T(0))
      return true;
    if (T(2) * drift_ <= budget)
      return false;                             // the declared motion alone proves the list valid
    const T limit2 = T(0.25) * budget * budget; // 2 max|d| > budget  <=>  max|d|^2 > budget^2/4
    ++measured_;
    const T b00 = h_(0, 0), b01 = h_(0, 1), b02 = h_(0, 2), b11 = h_(1, 1), b12 = h_(1, 2),
            b22 = h_(2, 2);
    const T* s = p.s.data()->data();
    const T* s0 = s_.data()->data();
    T max2 = 0;
    unsigned any = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      T x = s[3 * i] - s0[3 * i], y = s[3 * i + 1] - s0[3 * i + 1],
        z = s[3 * i + 2] - s0[3 * i + 2];
      x -= detail::round_small(x);
      y -= detail::round_small(y);
      z -= detail::round_small(z);
      const T dx = b00 * x + b01 * y + b02 * z, dy = b11 * y + b12 * z, dz = b22 * z;
      const T d2 = dx * dx + dy * dy + dz * dz;
      any |= static_cast<unsigned>(d2 > limit2);
      max2 = d2 > max2 ? d2 : max2;
    }
    if (any != 0)
      return true;
    drift_ = std::sqrt(max2); // measured: max_i |H_b ds_i| now (<= budget / 2)
    return false;
  }
  /// Displacement passes run by exceeded() (the declared motion spared the other calls).
  [[nodiscard]] std::size_t measured_count() const noexcept { return measured_; }

  /// The reference as tables `<key>.positions` and `<key>.cell` (exact continuation state).
  void save(state_record<T>& rec, const std::string& key) const {
    std::vector<T> pos(3 * s_.size());
    for (std::size_t i = 0; i < s_.size(); ++i)
      for (int k = 0; k < 3; ++k)
        pos[3 * i + static_cast<std::size_t>(k)] = s_[i][k];
    rec.put(key + ".positions", 3, std::move(pos));
    rec.put_mat(key + ".cell", h_);
    rec.put_scalars(key + ".drift", {drift_});
    rec.put_ints(key + ".measured", 1, {measured_});
  }
  void load(const state_record<T>& rec, const std::string& key, std::size_t n) {
    const std::vector<T>& pos = rec.reals(key + ".positions", 3);
    if (pos.size() != 3 * n && !pos.empty())
      rec.fail(key + ".positions", "expected 0 or " + std::to_string(n) + " rows");
    s_.resize(pos.size() / 3);
    for (std::size_t i = 0; i < s_.size(); ++i)
      s_[i] = vec3<T>(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]);
    const mat3<T> h = rec.mat(key + ".cell");
    if (!s_.empty()) { // a recorded cell: the inverse exactly as the cell derives it
      const triclinic_cell<T> c(h);
      h_ = c.h();
      h_inv_ = c.h_inv();
      h_norm_ = spectral_norm<T>(h_);
    }
    drift_ = rec.reals(key + ".drift", 1, 1)[0];
    measured_ = static_cast<std::size_t>(rec.count(key + ".measured"));
  }

private:
  typename particles<T>::vec_array s_;
  mat3<T> h_ = mat3<T>::Identity(), h_inv_ = mat3<T>::Identity();
  T h_norm_ = 1;
  /// Bound on max_i |H_b ds_i| since the record [a]: declared motion added to the last measure.
  mutable T drift_ = std::numeric_limits<T>::infinity();
  mutable std::size_t measured_ = 0;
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

  /// Optional (see neighbour/concepts.hpp): every particle moved by at most `ds` (reduced
  /// coordinates) since the previous update; lets the rebuild test skip its O(N) pass.
  void note_motion(T ds) noexcept {
    reference_.add_motion(ds);
    noted_ = true;
  }

  bool update(const particles<T>& p, const triclinic_cell<T>& c, T cutoff, bool force,
              pair_vector& out) {
    if (!noted_)
      reference_.forget_motion();
    noted_ = false;
    if (!force && built_ && p.size() == reference_.size() && !exceeded(p, c, cutoff))
      return false;
    binning_.build_pairs(p, c, cutoff + skin_, out, threads_);
    reference_.record(p, c);
    built_ = true;
    ++rebuilds_;
    return true;
  }

  /// Optional (see neighbour/concepts.hpp): threads for the build (OpenMP; the list is the same
  /// for every count).
  void set_threads(unsigned threads) noexcept { threads_ = std::max(1u, threads); }

  /// The rebuild criterion (see the header comment).
  [[nodiscard]] bool exceeded(const particles<T>& p, const triclinic_cell<T>& c, T cutoff) const {
    return reference_.exceeded(p, c, cutoff + skin_, skin_);
  }

  [[nodiscard]] std::size_t rebuild_count() const noexcept { return rebuilds_; }
  /// O(N) displacement passes of the rebuild test (the declared motion spared the other updates).
  [[nodiscard]] std::size_t displacement_tests() const noexcept {
    return reference_.measured_count();
  }
  [[nodiscard]] T skin() const noexcept { return skin_; }

  /// Optional (see neighbour/concepts.hpp): the list and its build reference, exactly.
  void save_state(state_record<T>& rec) const {
    rec.put_ints("verlet.builds", 1, {rebuilds_, built_ ? 1u : 0u});
    reference_.save(rec, "verlet.reference");
  }
  void load_state(const state_record<T>& rec, std::size_t n) {
    const auto& b = rec.ints("verlet.builds", 1, 2);
    rebuilds_ = static_cast<std::size_t>(b[0]);
    built_ = b[1] != 0;
    noted_ = false;
    reference_.load(rec, "verlet.reference", n);
  }

private:
  T skin_;
  bool built_ = false, noted_ = false;
  unsigned threads_ = 1;
  detail::cell_binning<T> binning_;
  detail::displacement_reference<T> reference_;
  std::size_t rebuilds_ = 0;
};

static_assert(motion_bounded<verlet_list<double>> && threaded_build<verlet_list<double>> &&
              !slot_tracking<verlet_list<double>> && restartable<verlet_list<double>>);

} // namespace gdem
