// gdem/measure/collision.hpp — measure a binary collision: contact duration and restitution.
//
// For a two-particle simulation, steps until the pair has touched and separated again, recording
// the overlap delta = R_1 + R_2 - |r_12| every step. The contact time is the time between the
// delta = 0 crossings, each located by linear interpolation between the bracketing steps; the
// normal restitution is e_n = -(v_12 . n)_after / (v_12 . n)_before (docs/theory.md §1).
#pragma once

#include "gdem/integrate/simulation.hpp"

#include <cmath>

namespace gdem {

template <scalar T>
struct collision_result {
  T contact_time = 0;
  T restitution = 0;
  T max_overlap = 0;
  std::uint64_t steps_in_contact = 0;
  bool completed = false;
};

template <class Sim>
collision_result<typename Sim::scalar_type> measure_collision(Sim& sim,
                                                              std::uint64_t max_steps = 1000000) {
  using T = typename Sim::scalar_type;
  auto overlap = [&] {
    const auto& p = sim.state();
    return p.radius[0] + p.radius[1] - sim.cell().min_image(p.s[0], p.s[1]).norm();
  };
  auto normal_velocity = [&] {
    const auto& p = sim.state();
    const vec3<T> r = sim.cell().min_image(p.s[0], p.s[1]);
    return (p.v[0] - p.v[1]).dot(r.normalized());
  };
  collision_result<T> res;
  const T vn_before = normal_velocity();
  T d_prev = overlap(), t_prev = sim.time();
  T t_in = -1;
  for (std::uint64_t k = 0; k < max_steps; ++k) {
    sim.step();
    const T d = overlap(), t = sim.time();
    if (t_in < T(0) && d_prev <= T(0) && d > T(0))
      t_in = t_prev + (t - t_prev) * (-d_prev) / (d - d_prev);
    if (t_in >= T(0)) {
      res.max_overlap = std::max(res.max_overlap, d);
      if (d > T(0))
        ++res.steps_in_contact;
      if (d_prev > T(0) && d <= T(0)) {
        const T t_out = t_prev + (t - t_prev) * d_prev / (d_prev - d);
        res.contact_time = t_out - t_in;
        res.restitution = -normal_velocity() / vn_before;
        res.completed = true;
        return res;
      }
    }
    d_prev = d;
    t_prev = t;
  }
  return res;
}

} // namespace gdem
