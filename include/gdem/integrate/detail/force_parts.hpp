// gdem/integrate/detail/force_parts.hpp — the deterministic part scheduler of the threaded step.
//
// The particles [0, n) are divided into P contiguous parts of about equal work (list rows plus
// particles), P = clamp(n / particles_per_part, threads, max_parts). `for_particles(n, body)` runs
// a range body over the team; `run(...)` runs the two-phase force region: each thread runs its
// block of parts downwards (writing directly into the parts above it in the block), then takes
// parts others have not claimed from the far ends of their blocks; after a barrier each part adds
// its deferred forces in descending order of source part and is kicked. The result depends on P
// only, never on the team size or on which thread ran which part. This class owns the claims, the
// blocks, the deferred buckets and their capacities; it never sees a contact law (the force pass
// and the kick are callables).
#pragma once

#include "gdem/core/pair_list.hpp"
#include "gdem/core/types.hpp"
#include "gdem/detail/hardware.hpp"
#include "gdem/detail/parallel.hpp"
#include "gdem/detail/timing.hpp"
#include "gdem/integrate/detail/force_kernel.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <type_traits>
#include <utility>
#include <vector>

namespace gdem::detail {

/// Threads' blocks of force parts (force_parts::share_parts): thread t owns the parts
/// [bounds[t], bounds[t + 1]) of `parts`. After a pass in which thread t ran ran[t] parts (its
/// own and those it took from others), move the blocks towards the smoothed shares (share, in
/// parts, updated here): a boundary moves only when its target is at least 0.75 part away (a
/// part flickering between two owners would move its data between caches every pass), and
/// every block keeps at least one part. With bounds not sized for the team, starts from equal
/// blocks. Needs parts >= team >= 1.
inline void adapt_blocks(std::vector<std::size_t>& bounds, std::vector<double>& share,
                         const std::vector<std::size_t>& ran, std::size_t parts) {
  const std::size_t team = ran.size();
  if (bounds.size() != team + 1 || share.size() != team || bounds.back() != parts) {
    bounds.resize(team + 1);
    share.assign(team, double(parts) / double(team));
    for (std::size_t t = 0; t <= team; ++t)
      bounds[t] = parts * t / team;
    return;
  }
  double total = 0;
  for (std::size_t t = 0; t < team; ++t) {
    share[t] = 0.75 * share[t] + 0.25 * double(ran[t]);
    total += share[t];
  }
  if (!(total > 0))
    return;
  double cum = 0;
  for (std::size_t t = 1; t < team; ++t) {
    cum += share[t - 1];
    const double target = double(parts) * cum / total;
    if (std::abs(target - double(bounds[t])) >= 0.75)
      bounds[t] = static_cast<std::size_t>(std::lround(target));
    bounds[t] = std::clamp(bounds[t], bounds[t - 1] + 1, parts - (team - t));
  }
}

/// Per part: the epoch it was last claimed in (force_parts::share_parts). A copy starts
/// unclaimed.
class part_claims {
public:
  part_claims() = default;
  part_claims(const part_claims& o) { reset(o.n_); }
  part_claims& operator=(const part_claims& o) {
    if (this != &o)
      reset(o.n_); // the epochs of the copied scheduler's counter must all be new here
    return *this;
  }
  part_claims(part_claims&& o) noexcept : a_(std::move(o.a_)), n_(std::exchange(o.n_, 0)) {}
  part_claims& operator=(part_claims&& o) noexcept {
    a_ = std::move(o.a_);
    n_ = std::exchange(o.n_, 0);
    return *this;
  }
  ~part_claims() = default;
  /// n parts; keeps the claims when the count is unchanged.
  void resize(std::size_t n) {
    if (n != n_ || !a_)
      reset(n);
  }
  /// n parts, all unclaimed.
  void reset(std::size_t n) {
    a_ = n ? std::make_unique<slot[]>(n) : nullptr;
    for (std::size_t c = 0; c < n; ++c)
      a_[c].epoch.store(0, std::memory_order_relaxed);
    n_ = n;
  }
  std::atomic<std::uint64_t>& operator[](std::size_t c) noexcept { return a_[c].epoch; }

private:
  struct alignas(64) slot { // one cache line each: claims of different parts do not collide
    std::atomic<std::uint64_t> epoch;
  };
  std::unique_ptr<slot[]> a_;
  std::size_t n_ = 0;
};

template <scalar T>
class force_parts {
public:
  /// Particles per part of the force pass (at most max_parts parts; see plan).
  static constexpr std::size_t particles_per_part = 625, max_parts = 32;

  explicit force_parts(unsigned threads = 1) : threads_(threads) {}

  /// OpenMP threads for a pass over `items` (1 below the threading threshold or without OpenMP).
  [[nodiscard]] int threads_for(std::size_t items) const noexcept {
#if defined(_OPENMP)
    if (threads_ > 1 && items >= 4096)
      return static_cast<int>(threads_);
#endif
    (void)items;
    return 1;
  }

  /// Number of parts (0: one thread).
  [[nodiscard]] std::size_t count() const noexcept {
    return chunk_.empty() ? 0 : chunk_.size() - 1;
  }
  [[nodiscard]] bool planned() const noexcept {
    return !chunk_.empty();
  }
  /// The threads' current blocks of parts (see adapt_blocks).
  [[nodiscard]] const std::vector<std::size_t>& blocks() const noexcept {
    return own_;
  }
  /// particle -> part (valid while planned()).
  [[nodiscard]] const std::uint32_t* part_of() const noexcept {
    return chunk_of_.data();
  }

  /// Threads read other parts' positions and velocities in the force pass, so the lines the
  /// drift and the kick then write are often shared with another core: fetching them for
  /// writing ahead (PREFETCHW, detail::sweep) lets the stores proceed without waiting for each
  /// invalidation (docs/performance.md, "The design of the step").
  [[nodiscard]] bool threads_share_lines() const noexcept {
    return chunk_.size() > 1 && detail::has_prefetchw();
  }

  /// Number of ranges for_particles runs over (and of the per-slot reductions).
  [[nodiscard]] std::size_t particle_slots(std::size_t n) const noexcept {
    if (!chunk_.empty())
      return chunk_.size() - 1;
    return threads_for(4 * n) > 1 ? std::size_t(threads_) : 1;
  }

  /// Split the n particles into P contiguous parts of about equal work (list rows plus
  /// particles, work_split), P = n / particles_per_part within [threads, max_parts], so that the
  /// threads can share the parts as they come free and a slower core takes fewer of them. P,
  /// and so the result, does not depend on the thread count while threads <= min(32, n / 625).
  /// `row` is the row index of `pairs` (grouped by first index).
  void plan(const pair_vector& pairs, const std::vector<std::uint32_t>& row, std::size_t n) {
    const std::size_t nt = static_cast<std::size_t>(threads_for(pairs.size()));
    if (nt <= 1) {
      chunk_.clear();
      return;
    }
    const std::size_t parts = std::max(nt, std::min(max_parts, n / particles_per_part));
    chunk_.resize(parts + 1);
    for (std::size_t c = 0; c <= parts; ++c)
      chunk_[c] = work_split(row, n, c, parts);
    chunk_of_.resize(n);
    for (std::size_t c = 0; c < parts; ++c)
      for (std::size_t i = chunk_[c]; i < chunk_[c + 1]; ++i)
        chunk_of_[i] = static_cast<std::uint32_t>(c);
    defer_.resize(parts * parts);
    // Each bucket can take every listed pair from its source part to its destination (a bound on
    // the touching ones), so the force passes never grow them: a bucket grows here, with room to
    // spare, only when a new list has more such pairs than its capacity.
    // last_source_[c]: the lowest part with a listed pair into c (c itself if none).
    defer_bound_.assign(parts * parts, 0);
    last_source_.resize(parts);
    for (std::size_t c = 0; c < parts; ++c)
      last_source_[c] = static_cast<std::uint32_t>(c);
    for (const index_pair& pr : pairs) {
      const std::uint32_t a = chunk_of_[pr.i], b = chunk_of_[pr.j];
      defer_bound_[a * parts + b] += a != b ? 1 : 0;
      last_source_[b] = std::min(last_source_[b], a); // (early kicks need ordered rows)
    }
    for (std::size_t q = 0; q < parts * parts; ++q)
      if (defer_[q].capacity() < defer_bound_[q])
        defer_[q].reserve(defer_bound_[q] + defer_bound_[q] / 4);
    // The parts whose last source is a: kick_parts_[kick_start_[a] .. kick_start_[a + 1]).
    kick_start_.assign(parts + 1, 0);
    for (std::size_t c = 0; c < parts; ++c)
      ++kick_start_[last_source_[c] + 1];
    for (std::size_t a = 0; a < parts; ++a)
      kick_start_[a + 1] += kick_start_[a];
    kick_parts_.resize(parts);
    fill_parts_.assign(kick_start_.begin(), kick_start_.end() - 1);
    for (std::size_t c = 0; c < parts; ++c)
      kick_parts_[fill_parts_[last_source_[c]]++] = static_cast<std::uint32_t>(c);
    kicked_.assign(parts, 0);
    claims_.resize(parts);
    // own_ is kept across re-plans: any contiguous blocks of the same part count are valid
    // (block_begin and adapt_blocks start from equal blocks when the count changes).
  }

  /// Run body(i0, i1) over the n particles in `particle_slots(n)` ranges: the parts, taken by the
  /// threads as they come free; else one contiguous range per thread (static partition); one
  /// range when single-threaded. body may also take the slot index as a third argument: a slot
  /// is a fixed particle range, whichever thread runs it.
  template <class F>
  void for_particles(std::size_t n, F&& f) {
    const int nt = threads_for(4 * n);
    auto call = [&](std::size_t i0, std::size_t i1, std::size_t t) {
      if constexpr (std::is_invocable_v<F&, std::size_t, std::size_t, std::size_t>)
        f(i0, i1, t);
      else
        f(i0, i1);
    };
    if (nt <= 1) {
      call(std::size_t{0}, n, std::size_t{0});
      return;
    }
#if defined(_OPENMP)
    if (!chunk_.empty()) {
      const std::uint64_t e = ++claim_epoch_;
#pragma omp parallel num_threads(nt)
      share_parts(detail::thread_index(), detail::team_size(), e,
                  [&](std::size_t c) { call(chunk_[c], chunk_[c + 1], c); });
      return;
    }
#pragma omp parallel num_threads(nt)
    {
      const std::size_t t = detail::thread_index();
      const std::size_t m = detail::team_size(); // <= nt
      call(n * t / m, n * (t + 1) / m, t);
    }
#endif
  }

  /// The threaded force pass with nt threads (deterministic: the result depends on the parts of
  /// plan only, not on which thread takes which part, nor on the thread count once P is fixed).
  /// With every list pair stored as i < j (`ordered`), the forces on part c come from its own
  /// rows and from lower parts (its sources), and each force is summed in one canonical order:
  /// c's own rows in row order, then the sources in descending part order. An owner runs its
  /// block downwards (share_parts), so a part it runs writes directly into the parts above it in
  /// the block (already done, in that order); the pairs into other blocks, and all of a part
  /// taken from another thread's block (those are below every part its owner runs), go to the
  /// bucket defer_[a * P + b]. After a barrier, each part b adds its deferred forces in
  /// descending order of their source parts a, all below its direct sources, and is kicked. A
  /// part whose lowest source (last_source_) its owner has just run is complete then and is
  /// kicked at once, while in cache. Without ordered rows every pair outside its own part is
  /// deferred.
  ///   pass(slot, i0, i1, own1, deferred, totals): the force pass over the rows [i0, i1) into
  ///     f and tq, writing directly to particles in [i0, own1), else to deferred[part of j];
  ///   kick(c, i0, i1): the end-of-step kick of part c (called only with `kick`).
  /// f and tq of a part are zeroed first unless `zeroed`. Returns the pair sums, added in part
  /// order; fills the thread statistics of `timings` when it is not null.
  template <class Pass, class Kick>
  pair_totals<T> run(int nt, bool zeroed, bool ordered, bool kick, vec3<T>* f, vec3<T>* tq,
                     step_timings* timings, Pass&& pass, Kick&& kick_part) {
    const std::uint64_t e0 = begin_run(nt);
    std::size_t team_size = 1;
#if defined(_OPENMP)
#pragma omp parallel num_threads(nt)
#endif
    {
      const std::size_t t = detail::thread_index();
      const std::size_t team = detail::team_size();
      if (t == 0)
        team_size = team;
      double busy = 0;
      // Parts above the block's first owner-run part are finished when a lower one writes into
      // them; with unordered rows a part writes directly into itself only.
      const std::size_t block_end = block_begin(t + 1, team);
      ran_[t] = share_parts(
          t, team, e0,
          [&](std::size_t a, bool own) {
            const auto t_start = timings ? std::chrono::steady_clock::now()
                                         : std::chrono::steady_clock::time_point{};
            pass_part(a, own && ordered ? block_end : a + 1, e0, zeroed, ordered && kick, f, tq, t,
                      pass, kick_part);
            if (timings)
              busy +=
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
          },
          true);
      busy_[t] = busy;
#if defined(_OPENMP)
#pragma omp barrier
#endif
      share_parts(t, team, e0 + 1,
                  [&](std::size_t b) { complete_part(b, e0, kick, f, tq, kick_part); });
    }
    if (team_size > 1 && chunk_.size() - 1 >= team_size) {
      ran_.resize(team_size);
      detail::adapt_blocks(own_, share_, ran_, chunk_.size() - 1);
    }
    const pair_totals<T> tot = part_totals();
    if (timings)
      note_timings(*timings, tot);
    return tot;
  }

private:
  /// A new pair of claim epochs for run's two phases (the first returned) and cleared per-part
  /// sums and per-thread counters for a team of at most nt.
  std::uint64_t begin_run(int nt) {
    const std::uint64_t e0 = (claim_epoch_ += 2) - 1;
    chunk_tot_.assign(chunk_.size() - 1, pair_totals<T>{});
    busy_.assign(static_cast<std::size_t>(nt), -1.0); // -1: not in the team
    ran_.assign(static_cast<std::size_t>(nt), 0);
    return e0;
  }

  /// run's first phase for part a, run by thread t: the force pass over its rows, writing
  /// directly into the parts [a, top), then the kick of the parts in [a, top) whose last source
  /// is a (complete now) when `kick` (which needs ordered rows).
  template <class Pass, class Kick>
  void pass_part(std::size_t a, std::size_t top, std::uint64_t e0, bool zeroed, bool kick,
                 vec3<T>* f, vec3<T>* tq, std::size_t t, Pass& pass, Kick& kick_part) {
    const std::size_t parts = chunk_.size() - 1;
    const std::size_t i0 = chunk_[a], i1 = chunk_[a + 1];
    if (!zeroed)
      for (std::size_t i = i0; i < i1; ++i) {
        f[i].setZero();
        tq[i].setZero();
      }
    for (std::size_t b = 0; b < parts; ++b)
      defer_[a * parts + b].clear();
    pass(t, i0, i1, chunk_[top], &defer_[a * parts], chunk_tot_[a]);
    if (kick)
      for (std::size_t q = kick_start_[a]; q < kick_start_[a + 1]; ++q) {
        const std::size_t c = kick_parts_[q];
        if (c < top) {
          kick_part(c, chunk_[c], chunk_[c + 1]);
          kicked_[c] = e0;
        }
      }
  }

  /// run's second phase for part b: its deferred forces in descending order of source part,
  /// then its kick (unless the first phase kicked it: then nothing was deferred to it).
  template <class Kick>
  void complete_part(std::size_t b, std::uint64_t e0, bool kick, vec3<T>* f, vec3<T>* tq,
                     Kick& kick_part) {
    if (kicked_[b] == e0)
      return;
    const std::size_t parts = chunk_.size() - 1;
    for (std::size_t a = parts; a-- > 0;)
      for (const deferred_force<T>& d : defer_[a * parts + b]) {
        f[d.j] += vec3<T>(d.fx, d.fy, d.fz);
        tq[d.j] += vec3<T>(d.tx, d.ty, d.tz);
      }
    if (kick)
      kick_part(b, chunk_[b], chunk_[b + 1]);
  }

  /// The parts' pair sums, added in part order.
  [[nodiscard]] pair_totals<T> part_totals() const {
    pair_totals<T> tot;
    for (const auto& x : chunk_tot_) {
      tot.virial += x.virial;
      tot.touching += x.touching;
      tot.bearing += x.bearing;
    }
    return tot;
  }

  /// The thread statistics of the last run into `timings`.
  void note_timings(step_timings& timings, const pair_totals<T>& tot) const {
    const double slowest = *std::max_element(busy_.begin(), busy_.end());
    for (const double x : busy_)
      if (x >= 0)
        timings.force_wait += slowest - x;
    timings.parted_contacts += tot.touching;
    for (const auto& d : defer_)
      timings.deferred_contacts += d.size();
  }

  /// First particle of part t of nt: the smallest i with rows_before(i) + i >= t (pairs + n) /
  /// nt, so that each part gets about the same number of list pairs plus particles (an even
  /// split by particle count would give the first part the periodic-wrap pairs of a spatially
  /// sorted list).
  [[nodiscard]] static std::size_t work_split(const std::vector<std::uint32_t>& row, std::size_t n,
                                              std::size_t t, std::size_t nt) noexcept {
    if (t >= nt)
      return n;
    const std::size_t target = (std::size_t(row[n]) + n) * t / nt;
    std::size_t lo = 0, hi = n;
    while (lo < hi) {
      const std::size_t mid = lo + (hi - lo) / 2;
      if (row[mid] + mid < target)
        lo = mid + 1;
      else
        hi = mid;
    }
    return lo;
  }

  /// First part of thread t's block in a team of `team` (t = team: the part count).
  [[nodiscard]] std::size_t block_begin(std::size_t t, std::size_t team) const noexcept {
    const std::size_t parts = chunk_.size() - 1;
    if (own_.size() == team + 1 && own_.back() == parts)
      return own_[t];
    return parts * t / team;
  }

  /// Thread t of a team of `team` runs body(c, own) for parts c: first its own parts (own =
  /// true), the t-th of team contiguous blocks (block_begin), in ascending order, or descending
  /// with `own_descending` (the same particles each pass and step, so they stay in that core's
  /// cache); then, when done, the parts others have not yet claimed (own = false), from the far
  /// ends of their blocks (a slower core takes fewer). Every part runs once per `epoch`, which
  /// must be new for each call within a parallel region and the same for all threads. Returns the
  /// number of parts this thread ran. With `own_descending`, the parts an owner runs are always
  /// the top of its block and those taken from it the bottom, which run relies on: an owner
  /// claims downwards and others upwards, so a part taken above one the owner ran would have been
  /// tried by its taker after the owner's, and by the owner before it.
  template <class Body>
  std::size_t share_parts(std::size_t t, std::size_t team, std::uint64_t epoch, Body&& body,
                          bool own_descending = false) {
    const auto claim = [&](std::size_t c) {
      // Acquire: an owner that finds a part taken must see everything its taker did before
      // (the ordering of owner-run and taken parts below depends on it).
      std::uint64_t seen = claims_[c].load(std::memory_order_acquire);
      return seen != epoch &&
             claims_[c].compare_exchange_strong(seen, epoch, std::memory_order_acq_rel);
    };
    const auto run_part = [&](std::size_t c, bool own) {
      if constexpr (std::is_invocable_v<Body&, std::size_t, bool>)
        body(c, own);
      else
        body(c);
    };
    std::size_t ran = 0;
    const std::size_t b0 = block_begin(t, team), b1 = block_begin(t + 1, team);
    for (std::size_t q = 0; q < b1 - b0; ++q) {
      const std::size_t c = own_descending ? b1 - 1 - q : b0 + q;
      if (claim(c)) {
        run_part(c, true);
        ++ran;
      }
    }
    for (std::size_t o = 1; o < team; ++o) {
      const std::size_t u = (t + o) % team, first = block_begin(u, team),
                        end = block_begin(u + 1, team);
      for (std::size_t q = 0; q < end - first; ++q) {
        const std::size_t c = own_descending ? first + q : end - 1 - q;
        if (claim(c)) {
          run_part(c, false);
          ++ran;
        }
      }
    }
    return ran;
  }

  unsigned threads_ = 1;
  // Part c is the particle range [chunk_[c], chunk_[c + 1]) (empty: one thread); chunk_of_[i] is
  // particle i's part; defer_[a * P + b] holds the forces of part a's pairs on particles of part
  // b; chunk_tot_ the pair sums of each part.
  std::vector<std::size_t> chunk_;
  std::vector<std::uint32_t> chunk_of_;
  std::vector<std::vector<deferred_force<T>>> defer_;
  std::vector<std::size_t> defer_bound_;   ///< per bucket: listed pairs between its two parts
  std::vector<std::uint32_t> last_source_; ///< per part: the lowest part with a pair into it
  std::vector<std::size_t> kick_start_;    ///< per part a: kick_parts_ range of last source a
  std::vector<std::uint32_t> kick_parts_;
  std::vector<std::size_t> fill_parts_;
  std::vector<std::uint64_t> kicked_; ///< per part: the epoch it was kicked in the first phase
  std::vector<pair_totals<T>> chunk_tot_;
  part_claims claims_;
  std::uint64_t claim_epoch_ = 0;
  // The threads' blocks of parts (share_parts): thread t owns [own_[t], own_[t + 1]) (empty:
  // equal blocks); share_ the smoothed number of parts each took, ran_ those of the last pass.
  std::vector<std::size_t> own_;
  std::vector<double> share_;
  std::vector<std::size_t> ran_;
  std::vector<double> busy_; ///< per thread: time in the last force pass (timings only)
};

} // namespace gdem::detail
