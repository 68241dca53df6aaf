// Regression: after a refiltering of the nested list, the per-pair touched flags must move
// with the springs. Left in their old slots, they let 42 pairs that had come apart keep their
// springs in this run.
#include "support/support.hpp"
#include "support/type_lists.hpp"

#include <gdem/contact/hooke.hpp>
#include <gdem/ensemble/constant_volume.hpp>

#include <doctest/doctest.h>

#include <set>

using namespace gdem_test;

namespace {
/// Pairs of the list that are apart (by a margin above round-off) but keep a spring.
template <class Sim>
std::size_t springs_of_pairs_apart(const Sim& sim, std::set<id_pair>& with_spring,
                                   std::size_t& opened) {
  const auto& p = sim.state();
  const auto& pairs = sim.pairs();
  const auto& h = sim.history().values();
  REQUIRE(h.size() == pairs.size());
  std::size_t bad = 0;
  std::set<id_pair> now;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const auto i = pairs[k].i, j = pairs[k].j;
    const double d = sim.cell().min_image(p.s[i], p.s[j]).norm();
    const double rsum = p.radius[i] + p.radius[j];
    const id_pair ids = std::minmax(p.id[i], p.id[j]);
    if (d > rsum * (1 + 1e-12)) {
      bad += h[k] != vec3::Zero() ? 1 : 0;
      opened += with_spring.count(ids);
    } else if (h[k] != vec3::Zero()) {
      now.insert(ids);
    }
  }
  with_spring.swap(now);
  return bad;
}
} // namespace

TEST_CASE_TEMPLATE_DEFINE("a spring resets when its contact opens: through refilterings, rebuilds, "
                          "sorts and threads",
                          S, spring_reset) {
  // The force loop zeroes a spring only when its pair was touching at its last evaluation and
  // is apart now (simulation::touched_); every path that changes the list or the histories must
  // keep that record right. After every step, no listed pair that is apart may keep a spring,
  // while many contacts open (and others close) in a sheared dense packing.
  auto [p, c] = dense_packing({.n = 1500, .phi = 0.6, .seed = 5, .v = 0.03, .w = 0.03});
  const auto cal = gdem::calibrate_hooke<double>(0.3);
  for (const unsigned threads : {1u, 2u}) {
    CAPTURE(threads);
    gdem::step_options<double> o;
    o.dt = cal.dt;
    o.threads = threads;
    o.sort_every = 2;
    const S nb = make_strategy<S>();
    gdem::simulation sim(p, c, gdem::hooke<double>(gdem::to_hooke_params(cal)),
                         gdem::constant_volume<double>(0.05), nb, o);
    std::set<id_pair> with_spring;
    std::size_t opened = 0, bad = 0;
    const std::size_t builds0 = sim.neighbour().rebuild_count();
    for (int k = 0; k < 300; ++k) {
      sim.step();
      bad += springs_of_pairs_apart(sim, with_spring, opened);
    }
    CHECK(bad == 0);
    CHECK(opened > 100);                                   // contacts did open
    CHECK(with_spring.size() > 500);                       // and springs are kept
    CHECK(sim.neighbour().rebuild_count() - builds0 >= 2); // with list rebuilds and sorts
  }
}
TEST_CASE_TEMPLATE_APPLY(spring_reset, gdem_test::verlet_strategies);
