// gdem/stats/blocking.hpp — standard error of the mean of a correlated series by blocking
// (Flyvbjerg & Petersen, J. Chem. Phys. 91, 461 (1989)); docs/theory.md §6.
//
// Level 0 is the series itself (n_0 = n samples). Level k+1 pair-averages level k,
// x'_i = (x_{2i} + x_{2i+1})/2, dropping an odd last sample; block size B_k = 2^k samples. Per
// level, with c0 the biased variance of the n_k values:
//   s_k = sqrt(c0 / (n_k - 1))         (estimate of the standard error of the mean)
//   e_k = s_k / sqrt(2 (n_k - 1))      (its own standard deviation)
// s_k rises with k while blocks are shorter than the correlation time and then stays on a plateau.
// Choice of level (documented criterion): among levels with at least min_blocks = 8 blocks, the
// first with B_k^3 > 2 n (m_k/s_0)^4 (Lee et al., Phys. Rev. E 83, 066706 (2011), there with s_k),
// which balances the O(tau/B) bias against the O(sqrt(B/n)) noise; m_k = max_{j<=k} s_j, so that
// a level whose s_k dips by noise below a finer one is not taken for the plateau. e_k states the
// noise of the value s_k read there.
// Since (s_k/s_0)^2 -> g = 2 tau_int (tau_int in samples), a level with 8 or more blocks passes
// only when n > 32 g = 64 tau_int. plateau_found requires that level and every later level with
// at least check_blocks = 4 blocks to agree with it, |s_j - s_k| <= consistency sqrt(e_j^2 + e_k^2)
// with e_j = s_k / sqrt(2 (n_j - 1)) its spread if the plateau is real. No later level need exist:
// a still-rising s_k fails this check or the Lee criterion itself.
// Without a plateau the reported error is the largest s_k over the levels with min_blocks blocks
// (a lower bound: the series is too short or not stationary) and plateau_found = false.
// Edge cases: n = 0 gives NaN mean; n = 1 gives NaN error; a series constant to rounding (spread
// <= 64 epsilon |mean|) has a plateau at its level-0 error (0 when exactly constant). Accumulation
// is in double at least, so float series are fine. combine_realisations: the mean of R independent
// runs' means (equal weights), with two standard errors: between runs, sd(means)/sqrt(R) (R >= 2),
// and within runs, sqrt(sum se_r^2)/R; the reported one is the larger (R = 3 gives the between-run
// estimate only 2 degrees of freedom).
#pragma once

#include "gdem/core/types.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <ranges>
#include <type_traits>
#include <vector>

namespace gdem {

/// Any contiguous sized range of floating-point values (std::vector, std::span, std::array...).
template <class R>
concept scalar_series = std::ranges::contiguous_range<R> && std::ranges::sized_range<R> &&
    scalar<std::remove_cv_t<std::ranges::range_value_t<R>>>;

template <scalar_series R>
using series_scalar_t = std::remove_cv_t<std::ranges::range_value_t<R>>;

struct blocking_options {
  std::size_t min_blocks = 8;   ///< the level read as the plateau has at least this many blocks
  std::size_t check_blocks = 4; ///< later levels with at least this many blocks must agree
  double consistency = 3.0;     ///< agreement of later levels, in combined sigmas
};

template <scalar T = double>
struct blocking_level {
  std::size_t block_size = 0; ///< B_k = 2^k samples
  std::size_t n_blocks = 0;   ///< n_k
  T variance = 0;             ///< c0 at this level (biased variance of the block means)
  T std_error = 0;            ///< s_k = sqrt(c0/(n_k - 1))
  T std_error_error = 0;      ///< e_k = s_k / sqrt(2 (n_k - 1))
};

template <scalar T = double>
struct blocking_result {
  std::size_t n = 0;             ///< samples
  T mean = 0;                    ///< mean of all n samples
  T std_error = 0;               ///< standard error of the mean (plateau value, see header)
  T std_error_error = 0;         ///< uncertainty of std_error
  bool plateau_found = false;    ///< false: std_error is only a lower bound
  std::size_t plateau_level = 0; ///< level reported (index into levels)
  std::vector<blocking_level<T>> levels;
};

namespace detail {
template <class T>
using accumulate_t = std::conditional_t<(sizeof(T) < sizeof(double)), double, T>;

/// Every blocking level of `work` (overwritten by the pair averaging), level 0 first.
template <class T, class A>
std::vector<blocking_level<T>> blocking_levels(std::vector<A>& work) {
  std::vector<blocking_level<T>> levels;
  std::size_t m = work.size();
  std::size_t block = 1;
  while (m >= 2) {
    A level_mean = 0;
    for (std::size_t i = 0; i < m; ++i)
      level_mean += work[i];
    level_mean /= A(m);
    A c0 = 0;
    for (std::size_t i = 0; i < m; ++i) {
      const A d = work[i] - level_mean;
      c0 += d * d;
    }
    c0 /= A(m);
    const A s = std::sqrt(c0 / A(m - 1));
    levels.push_back({block, m, T(c0), T(s), T(s / std::sqrt(A(2) * A(m - 1)))});
    const std::size_t half = m / 2;
    for (std::size_t i = 0; i < half; ++i)
      work[i] = A(0.5) * (work[2 * i] + work[2 * i + 1]);
    m = half;
    block *= 2;
  }
  return levels;
}

/// The first of levels 0..usable-1 meeting B^3 > 2 n (m_k/s_0)^4, with m_k = max_{j<=k} s_j, or
/// `usable` if none does.
template <class A, class T>
std::size_t lee_level(const std::vector<blocking_level<T>>& lv, std::size_t n, std::size_t usable) {
  const A s0 = A(lv.front().std_error);
  A highest = 0;
  for (std::size_t k = 0; k < usable; ++k) {
    const A b = A(lv[k].block_size);
    highest = std::max(highest, A(lv[k].std_error));
    const A ratio = highest / s0;
    if (b * b * b > A(2) * A(n) * ratio * ratio * ratio * ratio)
      return k;
  }
  return usable;
}

/// Whether every later level with at least `check_blocks` blocks agrees with the chosen one; e_j
/// is taken at the chosen s_k (the plateau hypothesis), not at a level's own, noisy s_j.
template <class A, class T>
bool plateau_agrees(const std::vector<blocking_level<T>>& lv, std::size_t chosen,
                    const blocking_options& opt) {
  const std::size_t check_blocks = std::max<std::size_t>(opt.check_blocks, 2);
  for (std::size_t j = chosen + 1; j < lv.size() && lv[j].n_blocks >= check_blocks; ++j) {
    const A sk = A(lv[chosen].std_error), diff = std::abs(A(lv[j].std_error) - sk);
    const A ej = sk / std::sqrt(A(2) * A(lv[j].n_blocks - 1)), ek = A(lv[chosen].std_error_error);
    if (diff > A(opt.consistency) * std::sqrt(ej * ej + ek * ek))
      return false;
  }
  return true;
}
} // namespace detail

/// Blocking analysis of the series x (header comment).
template <scalar_series R, scalar T = series_scalar_t<R>>
blocking_result<T> block_average(const R& x, const blocking_options& opt = {}) {
  using acc = detail::accumulate_t<T>;
  const T nan = std::numeric_limits<T>::quiet_NaN();
  blocking_result<T> res;
  res.n = std::ranges::size(x);
  if (res.n == 0) {
    res.mean = res.std_error = res.std_error_error = nan;
    return res;
  }
  std::vector<acc> work(std::ranges::begin(x), std::ranges::end(x));
  acc total = 0;
  for (acc v : work)
    total += v;
  res.mean = T(total / acc(res.n));
  if (res.n < 2) {
    res.std_error = res.std_error_error = nan;
    return res;
  }
  res.levels = detail::blocking_levels<T>(work);

  const auto& lv = res.levels;
  const std::size_t min_blocks = std::max<std::size_t>(opt.min_blocks, 2);
  std::size_t usable = 0; // levels 0..usable-1 have enough blocks
  while (usable < lv.size() && lv[usable].n_blocks >= min_blocks)
    ++usable;
  if (usable == 0) {
    res.std_error = lv.front().std_error;
    res.std_error_error = lv.front().std_error_error;
    return res;
  }
  const auto [lo, hi] = std::ranges::minmax_element(work);
  const acc rounding = acc(64) * std::numeric_limits<T>::epsilon() * std::abs(acc(res.mean));
  if (*hi - *lo <= rounding) { // constant, to rounding (e.g. phi at constant volume)
    res.std_error = lv.front().std_error;
    res.std_error_error = lv.front().std_error_error;
    res.plateau_found = true;
    return res;
  }

  const std::size_t chosen = detail::lee_level<acc>(lv, res.n, usable);
  if (chosen < usable) {
    res.plateau_found = detail::plateau_agrees<acc>(lv, chosen, opt);
    res.plateau_level = chosen;
  }
  if (!res.plateau_found) {
    std::size_t best = 0;
    for (std::size_t k = 1; k < usable; ++k)
      if (lv[k].std_error > lv[best].std_error)
        best = k;
    res.plateau_level = best;
  }
  res.std_error = lv[res.plateau_level].std_error;
  res.std_error_error = lv[res.plateau_level].std_error_error;
  return res;
}

template <scalar T = double>
struct combined_estimate {
  std::size_t n_runs = 0;
  T mean = 0;              ///< mean of the runs' means
  T std_error = 0;         ///< max(std_error_between, std_error_within)
  T std_error_between = 0; ///< sd of the runs' means / sqrt(R); NaN for R < 2
  T std_error_within = 0;  ///< sqrt(sum se_r^2)/R from the runs' own errors
  bool all_plateaus = true;
};

/// Combine independent realisations given their means and (optionally, same length) standard
/// errors; an empty `std_errors` leaves std_error_within = 0.
template <scalar T>
combined_estimate<T> combine_realisations(const std::vector<T>& means,
                                          const std::vector<T>& std_errors = {}) {
  detail::require(std_errors.empty() || std_errors.size() == means.size(), "std_errors",
                  "must be empty or one per run");
  combined_estimate<T> c;
  c.n_runs = means.size();
  const T nan = std::numeric_limits<T>::quiet_NaN();
  if (means.empty()) {
    c.mean = c.std_error = c.std_error_between = c.std_error_within = nan;
    return c;
  }
  using acc = detail::accumulate_t<T>;
  acc sum = 0;
  for (T v : means)
    sum += v;
  const acc mean = sum / acc(means.size());
  c.mean = T(mean);
  if (means.size() >= 2) {
    acc ss = 0;
    for (T v : means)
      ss += (acc(v) - mean) * (acc(v) - mean);
    c.std_error_between = T(std::sqrt(ss / acc(means.size() - 1) / acc(means.size())));
  } else {
    c.std_error_between = nan;
  }
  acc se2 = 0;
  for (T e : std_errors)
    se2 += acc(e) * acc(e);
  c.std_error_within = T(std::sqrt(se2) / acc(means.size()));
  c.std_error =
      means.size() >= 2 ? std::max(c.std_error_between, c.std_error_within) : c.std_error_within;
  return c;
}

/// Combine blocking results of independent runs of the same state point.
template <scalar T>
combined_estimate<T> combine_realisations(const std::vector<blocking_result<T>>& runs) {
  std::vector<T> means, errors;
  means.reserve(runs.size());
  errors.reserve(runs.size());
  bool all = true;
  for (const auto& r : runs) {
    means.push_back(r.mean);
    errors.push_back(r.std_error);
    all = all && r.plateau_found;
  }
  combined_estimate<T> c = combine_realisations(means, errors);
  c.all_plateaus = all;
  return c;
}

} // namespace gdem
