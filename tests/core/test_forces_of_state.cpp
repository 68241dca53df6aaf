// Computing the forces of a given state does not change it: constructing a simulation and
// refresh() leave the tangential springs as they were (they advance only in a step).
#include "support/support.hpp"

#include <gdem/contact/hooke.hpp>

#include <doctest/doctest.h>

using namespace gdem_test;

namespace {
auto sliding_pair() {
  const auto cal = gdem::calibrate_hooke<double>(0.5);
  // Overlapping by 0.05 with a tangential relative velocity: a step loads the spring.
  return two_spheres(gdem::hooke<double>(gdem::to_hooke_params(cal)), cal.dt, vec3(0.95, 0.0, 0.0),
                     vec3(0.0, 0.1, 0.0));
}
} // namespace

TEST_CASE("constructing a simulation does not advance the tangential springs") {
  auto sim = sliding_pair();
  CHECK(sim.contact_count() == 1);
  CHECK(sim.contact_histories().empty()); // no spring before the first step
  sim.step();
  const auto loaded = sim.contact_histories();
  REQUIRE(loaded.size() == 1);
  CHECK(loaded[0].h.norm() > 0.0);
}

TEST_CASE("refresh() recomputes the forces without changing the springs") {
  auto sim = sliding_pair();
  sim.run(3);
  const auto before = sim.contact_histories();
  REQUIRE(before.size() == 1);
  sim.refresh();
  const auto after = sim.contact_histories();
  REQUIRE(after.size() == 1);
  CHECK(after[0].h == before[0].h);
  const vec3 f_once = sim.state().f[0];
  sim.refresh();
  CHECK(sim.contact_histories()[0].h == before[0].h);
  CHECK(sim.state().f[0] == f_once); // the same state gives the same forces
}
