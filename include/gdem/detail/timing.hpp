// gdem/detail/timing.hpp — the optional wall-time split of the step (benchmarks only) and the
// scope timer that fills it.
#pragma once

#include <chrono>
#include <cstdint>

namespace gdem {

/// Wall time [s] accumulated by parts of the step while timings are enabled (benchmarks only).
struct step_timings {
  double neighbour = 0; ///< neighbour update, with the history save/restore at rebuilds
  /// Of `neighbour`: the strategy's own update (rebuild tests, builds, refilterings); the rest
  /// is the simulation's bookkeeping (histories, grouping, part plan, spatial sorts).
  double neighbour_lists = 0;
  double forces = 0;   ///< the fused force loop (forces, torques, virial)
  double ensemble = 0; ///< cell half-kicks (with their kinetic energy) and the internal stress
  double total = 0;    ///< whole steps; integration = total - the parts above
  /// Threads: the force loop's summed time of each thread minus the slowest thread's, i.e. the
  /// time threads waited at its barrier (0 for one thread; part of `forces`).
  double force_wait = 0;
  /// Threads: contacts evaluated by the parted force pass, and those of them whose force on the
  /// second particle went to a deferred bucket instead of being written directly.
  std::uint64_t parted_contacts = 0, deferred_contacts = 0;
};

namespace detail {
/// Adds the lifetime of the scope to *acc (no-op when acc is null).
class scoped_timer {
public:
  explicit scoped_timer(double* acc) noexcept : acc_(acc) {
    if (acc_)
      t0_ = std::chrono::steady_clock::now();
  }
  ~scoped_timer() {
    if (acc_)
      *acc_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }
  scoped_timer(const scoped_timer&) = delete;
  scoped_timer& operator=(const scoped_timer&) = delete;

private:
  double* acc_;
  std::chrono::steady_clock::time_point t0_{};
};
} // namespace detail

} // namespace gdem
