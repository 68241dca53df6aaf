// gdem/detail/parallel.hpp — thread index and team size that compile without OpenMP, and an
// ordered parallel join (the same output for every team size).
#pragma once

#include <cstddef>
#include <vector>

#if defined(_OPENMP)
#include <omp.h>
#endif

namespace gdem::detail {

/// This thread's index in the current team (0 outside a parallel region or without OpenMP).
inline std::size_t thread_index() noexcept {
#if defined(_OPENMP)
  return static_cast<std::size_t>(omp_get_thread_num());
#else
  return 0;
#endif
}

/// The size of the current team (1 outside a parallel region or without OpenMP).
inline std::size_t team_size() noexcept {
#if defined(_OPENMP)
  return static_cast<std::size_t>(omp_get_num_threads());
#else
  return 1;
#endif
}

/// out = the items body(k0, k1, o) appends for [k0, k1), over [0, m) in order. With `threads` > 1
/// (OpenMP) each thread appends for a contiguous part of [0, m) into its own vector of `parts`,
/// and the parts are joined in order: the same out for every thread count (and for a team
/// smaller than asked). `parts` is kept by the caller, so that nothing is allocated once grown.
template <class Item, class Body>
void collect_in_order(unsigned threads, std::size_t m, std::vector<std::vector<Item>>& parts,
                      std::vector<Item>& out, Body&& body) {
  out.clear();
#if defined(_OPENMP)
  if (threads > 1) {
    parts.resize(threads);
    for (auto& part : parts)
      part.clear();
    const auto nt = static_cast<int>(threads);
#pragma omp parallel num_threads(nt)
    {
      const std::size_t t = thread_index();
      const std::size_t w = team_size();
      // The vectors of `parts` are adjacent: appending to parts[t] in place would write its end
      // pointer to a cache line the other threads write too (false sharing; it made the threads
      // no faster than one). Each thread appends to a vector of its own stack and hands the
      // buffer back.
      std::vector<Item> mine;
      mine.swap(parts[t]);
      body(m * t / w, m * (t + 1) / w, mine);
      mine.swap(parts[t]);
    }
    for (const auto& part : parts)
      out.insert(out.end(), part.begin(), part.end());
    return;
  }
#else
  (void)threads, (void)parts;
#endif
  body(std::size_t(0), m, out);
}

} // namespace gdem::detail
