// gdem/run/observer.hpp — observers: callables invoked every K steps with a const view of the
// simulation, for a program's own outputs and checks.
//
//   gdem::run::advance(sim, 10000, gdem::run::every(100, [&](const auto& s) { ... }),
//                      gdem::run::every(1000, write_frame));
//
// advance steps `sim` one step at a time; after each step whose count sim.step_count() is a
// multiple of an observer's K, it calls that observer with `const Sim&`. Observers run in the
// order given; an exception from one ends the run at that step (the state stays as it is).
#pragma once

#include "gdem/core/types.hpp"

#include <concepts>
#include <cstdint>
#include <utility>

namespace gdem::run {

/// A callable and its period K (in steps).
template <class F>
struct periodic {
  std::uint64_t every;
  F call;
};

/// The observer `f`, called every `k` > 0 steps.
template <class F>
[[nodiscard]] periodic<F> every(std::uint64_t k, F f) {
  detail::require(k > 0, "run.every", "the period must be > 0 steps");
  return {k, std::move(f)};
}

/// Advance `sim` by `steps` steps, calling each observer at the multiples of its period.
template <class Sim, class... F>
requires(std::invocable<F&, const Sim&>&&...) void advance(Sim& sim, std::uint64_t steps,
                                                           periodic<F>... observers) {
  for (std::uint64_t k = 0; k < steps; ++k) {
    sim.step();
    const std::uint64_t n = sim.step_count();
    auto notify = [&](auto& o) {
      if (n % o.every == 0)
        o.call(std::as_const(sim));
    };
    (notify(observers), ...);
  }
}

} // namespace gdem::run
