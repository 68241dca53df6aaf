// Regression: springs given to set_contact_histories must be used once. With a strategy that
// does not rebuild when asked to, the given table stayed marked as pending, so the next list
// build skipped saving the current springs and restored the old table instead.
#include "support/support.hpp"

#include <gdem/contact/hooke.hpp>
#include <gdem/ensemble/constant_volume.hpp>
#include <gdem/neighbour/verlet_list.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <map>

using namespace gdem_test;

namespace {
/// A Verlet list that rebuilds only when its displacement test says so, even when the simulation
/// asks for a rebuild (a strategy may: the list stays valid).
struct rebuild_when_needed {
  using scalar_type = double;
  gdem::verlet_list<double> list{0.3};
  bool update(const gdem::particles<double>& p, const gdem::triclinic_cell<double>& c,
              double cutoff, bool /*force*/, gdem::pair_vector& out) {
    return list.update(p, c, cutoff, false, out);
  }
  [[nodiscard]] std::size_t rebuild_count() const noexcept { return list.rebuild_count(); }
  [[nodiscard]] double skin() const noexcept { return list.skin(); }
};
static_assert(gdem::neighbour_strategy<rebuild_when_needed>);
} // namespace

TEST_CASE("springs given to set_contact_histories are not restored again at a later rebuild") {
  // A sheared dense packing whose springs are erased (an empty table given) just after a list
  // build, with a strategy that does not rebuild for the call. Over the steps to its next own
  // build the contacts grow new springs; across that build each spring must change by one
  // step's increment only, not fall back to the given (empty) table.
  auto [p, c] = dense_packing({.n = 400, .phi = 0.62, .seed = 3, .v = 0.03, .w = 0.03});
  const auto cal = gdem::calibrate_hooke<double>(0.3);
  // Sheared slowly enough that no flip (which asks for a rebuild too) comes in the run.
  gdem::simulation a(p, c, gdem::hooke<double>(gdem::to_hooke_params(cal)),
                     gdem::constant_volume<double>(0.01), rebuild_when_needed{}, cal.dt);
  auto step_to_next_build = [&a] {
    const std::size_t builds = a.neighbour().rebuild_count();
    int k = 0;
    for (; a.neighbour().rebuild_count() == builds && k < 900; ++k)
      a.step();
    return k;
  };
  REQUIRE(step_to_next_build() < 900);
  const std::size_t builds = a.neighbour().rebuild_count();
  a.set_contact_histories({});
  REQUIRE(a.neighbour().rebuild_count() == builds); // no rebuild for the call
  REQUIRE(histories_by_id(a).empty());
  decltype(histories_by_id(a)) before;
  int k = 0;
  for (; a.neighbour().rebuild_count() == builds && k < 900; ++k) {
    before = histories_by_id(a);
    a.step();
  }
  REQUIRE(a.neighbour().rebuild_count() == builds + 1);
  REQUIRE(a.flip_count() == 0);
  const auto after = histories_by_id(a);
  double change = 0, size = 0;
  std::size_t kept = 0;
  for (const auto& [key, u] : before) {
    const auto it = after.find(key);
    if (it == after.end())
      continue;
    ++kept;
    change += (it->second - u).norm();
    size += u.norm();
  }
  INFO("steps to the next build: ", k, ", springs kept across it: ", kept,
       ", sum |du| / sum |u| = ", change / size);
  CHECK(k > 8); // the springs had time to grow
  CHECK(kept > 100);
  CHECK(change < 0.3 * size);
}
