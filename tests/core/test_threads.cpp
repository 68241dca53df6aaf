// Threads (step_options::threads): deterministic for a given thread count, and equal to the
// single-threaded result up to round-off (the force sums are only re-associated).
#include "support.hpp"

#include <gdem/contact/hooke.hpp>
#include <gdem/ensemble/constant_volume.hpp>
#include <gdem/neighbour/verlet_list.hpp>

#include <doctest/doctest.h>

namespace {

auto sheared(unsigned threads, std::size_t sort_every) {
  auto [p, c] = gdem_test::dense_packing({.n = 1500, .phi = 0.6, .seed = 3, .v = 0.01, .w = 0.01});
  const auto cal = gdem::calibrate_hooke<double>(0.3);
  gdem::step_options<double> o;
  o.dt = cal.dt;
  o.threads = threads;
  o.sort_every = sort_every;
  return gdem::simulation(p, c, gdem::hooke<double>(gdem::to_hooke_params(cal)),
                          gdem::constant_volume<double>(0.01), gdem::verlet_list<double>(0.2), o);
}

} // namespace

TEST_CASE("threaded force loop: reproducible for a thread count, round-off close to serial") {
  auto a = sheared(2, 0), b = sheared(2, 0), s = sheared(1, 0);
  REQUIRE(s.pairs().size() >= 4096); // large enough for the threaded path
  for (int k = 0; k < 50; ++k) {
    a.step();
    b.step();
    s.step();
  }
  double dmax = 0, fscale = 0;
  for (std::size_t i = 0; i < a.state().size(); ++i) {
    CHECK(a.state().f[i] == b.state().f[i]); // bitwise: scheduling cannot change the sums
    CHECK(a.state().s[i] == b.state().s[i]);
    dmax = std::max(dmax, (a.state().f[i] - s.state().f[i]).norm());
    fscale = std::max(fscale, s.state().f[i].norm());
  }
  CHECK(a.stress() == b.stress());
  CHECK(dmax <= 1e-9 * fscale);
  CHECK((a.stress() - s.stress()).norm() <= 1e-9 * s.stress().norm());
}

TEST_CASE("spatial sorting keeps ids, histories and the physics") {
  auto a = sheared(1, 0), b = sheared(1, 1); // b sorts at every list build
  for (int k = 0; k < 300; ++k) {
    a.step();
    b.step();
  }
  CHECK(b.neighbour().rebuild_count() > 1);
  // Compare particle by id.
  std::vector<std::size_t> slot(b.state().size());
  for (std::size_t k = 0; k < slot.size(); ++k)
    slot[b.state().id[k]] = k;
  double dmax = 0;
  for (std::size_t i = 0; i < a.state().size(); ++i) {
    const std::size_t k = slot[a.state().id[i]];
    dmax = std::max(dmax, (a.state().v[i] - b.state().v[k]).norm());
  }
  CHECK(dmax < 1e-9);
  CHECK((a.stress() - b.stress()).norm() < 1e-8 * a.stress().norm());
  CHECK(a.contact_count() == b.contact_count());
}
