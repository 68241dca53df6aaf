// Neighbour strategies (docs/neighbour.md; docs/theory.md §3): every strategy finds exactly the
// pairs an explicit image search finds, in tilted cells and after flips; the Verlet list never
// misses a contact while particles move and the cell deforms, and rebuilds when its criterion says.
#include "support/support.hpp"
#include "support/type_lists.hpp"

#include <gdem/core/linalg.hpp>
#include <gdem/neighbour/all_pairs.hpp>
#include <gdem/neighbour/linked_cells.hpp>
#include <gdem/neighbour/nested_verlet_list.hpp>
#include <gdem/neighbour/verlet_list.hpp>

#include <doctest/doctest.h>

#include <limits>
#include <random>
#include <set>

using namespace gdem_test;
using gdem::all_pairs;
using gdem::linked_cells;
using gdem::nested_verlet_list;
using gdem::verlet_list;

namespace {

constexpr double test_skin = 0.3;

template <class S>
S test_strategy() {
  if constexpr (std::same_as<S, verlet_list<double>>)
    return S(test_skin);
  else if constexpr (std::same_as<S, nested_verlet_list<double>>)
    return S(test_skin, 0.05);
  else
    return S{};
}

/// Random cell: lengths in [2.5, 6.5], tilts up to +-max_tilt of their length.
mat3 random_cell(std::mt19937_64& g, double max_tilt) {
  std::uniform_real_distribution<double> len(2.5, 6.5), tilt(-max_tilt, max_tilt);
  mat3 h = mat3::Zero();
  for (int k = 0; k < 3; ++k)
    h(k, k) = len(g);
  h(0, 1) = tilt(g) * h(0, 0);
  h(0, 2) = tilt(g) * h(0, 0);
  h(1, 2) = tilt(g) * h(1, 1);
  return h;
}

/// N uniformly random points (unit diameters: the strategies see only positions and the cutoff).
gdem::particles<double> random_points(std::mt19937_64& g, std::size_t n) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  gdem::particles<double> p;
  for (std::size_t i = 0; i < n; ++i)
    p.add_with_mass(vec3(u(g), u(g), u(g)), 1.0, 1.0);
  return p;
}

/// N random points whose radii are half the cutoff, so that "touching" and "closer than the
/// cutoff" are the same pairs for every strategy (the nested list uses the radii).
gdem::particles<double> points_with_reach(std::mt19937_64& g, std::size_t n, double cutoff) {
  auto p = random_points(g, n);
  for (auto& r : p.radius)
    r = 0.5 * cutoff;
  return p;
}

/// Random peculiar velocities, Gaussian components of standard deviation `sigma`.
std::vector<vec3> gaussian_velocities(std::mt19937_64& g, std::size_t n, double sigma) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<vec3> v(n);
  for (auto& vi : v)
    vi = sigma * vec3(gauss(g), gauss(g), gauss(g));
  return v;
}

/// One step of the moving test systems: s += dt H^-1 v (wrapped), then the cell sheared by
/// h_xy += shear h_yy (none for shear = 0). Returns the largest reduced step |ds|.
double advance(gdem::particles<double>& p, gdem::triclinic_cell<double>& cell,
               const std::vector<vec3>& v, double dt, double shear) {
  double ds_max = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const vec3 ds = dt * (cell.h_inv() * v[i]);
    ds_max = std::max(ds_max, ds.norm());
    p.s[i] = gdem::triclinic_cell<double>::wrap(p.s[i] + ds);
  }
  if (shear != 0) {
    mat3 h = cell.h();
    h(0, 1) += shear * h(1, 1);
    cell.set_h(h);
  }
  return ds_max;
}

/// Update `list` (kept by the caller: a strategy writes it only when it rebuilds) and return its
/// pairs closer than the cutoff as id pairs, after checking it is a half list (each pair once,
/// i != j) whose pairs lie within cutoff + skin when just built.
template <class S>
std::set<id_pair> listed_pairs(S& strategy, const gdem::particles<double>& p,
                               const gdem::triclinic_cell<double>& c, double cutoff, bool force,
                               gdem::pair_vector& list) {
  // A list that was not rebuilt may hold pairs that have since moved beyond cutoff + skin.
  const bool rebuilt = strategy.update(p, c, cutoff, force, list);
  std::set<id_pair> all, close;
  const double reach = cutoff + strategy.skin();
  bool in_reach = true, half_list = true;
  for (const auto& [i, j] : list) {
    half_list = half_list && i != j && i < p.size() && j < p.size() &&
                all.insert(std::minmax(p.id[i], p.id[j])).second;
    const double d = c.min_image(p.s[i], p.s[j]).norm();
    in_reach = in_reach && (!rebuilt || d < reach * (1 + 1e-12));
    if (d < cutoff)
      close.insert(std::minmax(p.id[i], p.id[j]));
  }
  CHECK(half_list);
  CHECK(in_reach);
  return close;
}

} // namespace

TEST_CASE_TEMPLATE_DEFINE(
    "every neighbour strategy finds exactly the all-pairs set within the cutoff", S,
    finds_all_pairs) {
  std::mt19937_64 g(2024);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  S strategy = test_strategy<S>();
  const double skin = strategy.skin();
  std::size_t systems = 0, pairs_seen = 0, flipped_systems = 0;
  while (systems < 120) {
    const gdem::triclinic_cell<double> cell(random_cell(g, 0.5)); // up to the reduction limit
    const double half_width = 0.5 * cell.min_width();
    if (half_width - skin < 0.6)
      continue;
    // Dense: about 1.2 points per unit volume (phi ~ 0.6 for unit spheres); cutoffs from 0.5 up
    // to the width limit, so linked cells run from one bin per direction to many.
    const auto n = static_cast<std::size_t>(std::clamp(1.2 * cell.volume(), 20.0, 280.0));
    const double cutoff = (0.5 + (0.999 * (half_width - skin) - 0.5) * u(g));
    REQUIRE_NOTHROW(cell.check_cutoff(cutoff + skin));
    const auto p = points_with_reach(g, n, cutoff);
    const auto reference = brute_force_pairs(p, cell, cutoff);
    gdem::pair_vector list;
    const auto found = listed_pairs(strategy, p, cell, cutoff, true, list);
    CHECK(found == reference);
    if (skin == 0.0)
      CHECK(list.size() == reference.size()); // nothing beyond the cutoff
    pairs_seen += reference.size();
    ++systems;

    // The same particles seen through a strongly tilted basis of the same lattice (H M), then
    // reduced by flips: positions never move, so the pairs are the same ones.
    gdem::int_mat3 m = gdem::int_mat3::Identity();
    m(0, 1) = static_cast<long long>(std::floor(5 * u(g))) - 2;
    m(0, 2) = static_cast<long long>(std::floor(5 * u(g))) - 2;
    m(1, 2) = static_cast<long long>(std::floor(5 * u(g))) - 2;
    gdem::triclinic_cell<double> tilted(mat3(cell.h() * m.cast<double>()));
    auto q = p;
    const gdem::int_mat3 m_inv = gdem::unimodular_inverse(m);
    for (auto& s : q.s)
      s = gdem::triclinic_cell<double>::apply_flip_to_reduced(m_inv, s);
    const gdem::int_mat3 flip = tilted.reduce();
    flipped_systems += flip != gdem::int_mat3::Identity() ? 1 : 0;
    for (auto& s : q.s)
      s = gdem::triclinic_cell<double>::apply_flip_to_reduced(gdem::unimodular_inverse(flip), s);
    CHECK((tilted.h() - cell.h()).norm() < 1e-12 * cell.h().norm()); // the unique reduced cell
    CHECK(listed_pairs(strategy, q, tilted, cutoff, true, list) == reference);
  }
  INFO("pairs within the cutoff over all systems: ", pairs_seen, ", flipped systems ",
       flipped_systems);
  CHECK(pairs_seen > 30000); // dense enough to matter (measured 41k-65k)
  CHECK(flipped_systems > 90);
  CHECK(strategy.rebuild_count() == 2 * systems); // forced every time
}
TEST_CASE_TEMPLATE_APPLY(finds_all_pairs, gdem_test::all_strategies);

TEST_CASE("linked cells and Verlet lists also agree in cells just inside the width limit") {
  // Thin cells (one or two bins along a direction, where the bin stencil wraps onto itself).
  std::mt19937_64 g(99);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  linked_cells<double> lc;
  verlet_list<double> vl(0.25);
  gdem::pair_vector list;
  for (int trial = 0; trial < 60; ++trial) {
    mat3 h = random_cell(g, 0.5);
    h(trial % 3, trial % 3) = 2.3 + 0.5 * u(g); // thin along one direction
    const gdem::triclinic_cell<double> cell(h);
    const double cutoff = 0.999 * 0.5 * cell.min_width() - 0.25;
    if (cutoff < 0.3)
      continue;
    const auto p = random_points(g, 150);
    const auto reference = brute_force_pairs(p, cell, cutoff);
    CHECK(listed_pairs(lc, p, cell, cutoff, true, list) == reference);
    CHECK(listed_pairs(vl, p, cell, cutoff, true, list) == reference);
  }
}

TEST_CASE_TEMPLATE_DEFINE(
    "Verlet lists never miss a contact while particles move and the cell deforms", S, never_miss) {
  // Random peculiar motion (a spread of speeds) plus a continuous deformation of the cell with
  // shear, dilation and compression (H <- exp(L dt) H), flipped whenever a tilt passes 0.6 of its
  // length (list rebuilt on flips). Every step the list, filtered by the true cutoff, must equal
  // the all-pairs set.
  std::mt19937_64 g(5);
  const double cutoff = 1.1, skin = 0.3, dt = 0.05;
  mat3 h0 = mat3::Zero();
  h0.diagonal() << 6.5, 6.0, 6.2;
  h0(0, 1) = 2.8;
  gdem::triclinic_cell<double> cell(h0);
  auto p = points_with_reach(g, 200, cutoff);
  const std::vector<vec3> v = gaussian_velocities(g, p.size(), 0.1);
  mat3 l = mat3::Zero();
  l(0, 1) = 0.6;
  l(0, 2) = -0.2;
  l(1, 2) = 0.3;
  l(0, 0) = 0.05;
  l(2, 2) = -0.04;
  const mat3 step_h = gdem::expm<double>(l * dt);
  S vl = test_strategy<S>(); // skin 0.3 (and an inner skin 0.05)
  all_pairs<double> ap;
  std::size_t flips = 0, steps = 300, missing = 0, pairs_checked = 0;
  bool force = true;
  gdem::pair_vector list;
  for (std::size_t k = 0; k < steps; ++k) {
    const auto found = listed_pairs(vl, p, cell, cutoff, force, list);
    force = false;
    gdem::pair_vector ref_list;
    ap.update(p, cell, cutoff, true, ref_list);
    std::set<id_pair> reference;
    for (const auto& [i, j] : ref_list)
      reference.insert(std::minmax(p.id[i], p.id[j]));
    for (const auto& pr : reference)
      missing += found.count(pr) ? 0 : 1;
    if (found != reference)
      CHECK(found == reference);
    pairs_checked += reference.size();
    // Move: peculiar drift in the current cell, then deform the cell (affine motion).
    for (std::size_t i = 0; i < p.size(); ++i)
      p.s[i] = gdem::triclinic_cell<double>::wrap(p.s[i] + dt * (cell.h_inv() * v[i]));
    mat3 h = step_h * cell.h();
    h(1, 0) = h(2, 0) = h(2, 1) = 0.0;
    cell.set_h(h);
    if (cell.needs_flip(0.6)) {
      const auto m = cell.reduce();
      for (auto& s : p.s)
        s = gdem::triclinic_cell<double>::apply_flip_to_reduced(gdem::unimodular_inverse(m), s);
      force = true;
      ++flips;
    }
    REQUIRE(0.5 * cell.min_width() > cutoff + skin);
  }
  INFO("pairs checked ", pairs_checked, ", flips ", flips, ", rebuilds ", vl.rebuild_count());
  CHECK(missing == 0);
  CHECK(flips >= 3);
  CHECK(pairs_checked > 50000);
  // The list is reused (rebuilds are a fraction of the steps), and every flip forced one.
  CHECK(vl.rebuild_count() >= flips + 1);
  CHECK(vl.rebuild_count() < steps / 3);
  CHECK(ap.rebuild_count() == steps);
}
TEST_CASE_TEMPLATE_APPLY(never_miss, gdem_test::verlet_strategies);

TEST_CASE("Verlet rebuild criterion: displacement and strain budgets") {
  std::mt19937_64 g(8);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double cutoff = 1.1, skin = 0.3;
  SUBCASE("equal speeds, fixed cell: rebuild when 2 k v dt > skin") {
    gdem::triclinic_cell<double> cell(9.0, 9.0, 9.0);
    auto p = random_points(g, 200);
    const double step = 0.0135; // |v| dt: 2 k step > skin first at k = 12
    std::vector<vec3> d(p.size());
    for (auto& di : d)
      di = step * vec3(gauss(g), gauss(g), gauss(g)).normalized();
    verlet_list<double> vl(skin);
    const int interval = static_cast<int>(std::floor(skin / (2 * step))) + 1;
    REQUIRE(interval == 12);
    const int steps = 240;
    for (int k = 0; k <= steps; ++k) {
      gdem::pair_vector list;
      const bool rebuilt = vl.update(p, cell, cutoff, false, list);
      CHECK(rebuilt == (k % interval == 0));
      for (std::size_t i = 0; i < p.size(); ++i)
        p.s[i] = gdem::triclinic_cell<double>::wrap(p.s[i] + cell.h_inv() * d[i]);
    }
    CHECK(vl.rebuild_count() == static_cast<std::size_t>(steps / interval + 1));
  }
  SUBCASE("particles at rest, simple shear: rebuild when strain (cutoff + skin) > skin") {
    gdem::triclinic_cell<double> cell(9.0, 8.0, 7.0);
    const auto p = random_points(g, 200);
    const double dgamma = 0.0041; // strain per step; rebuild when k dgamma > skin/(cutoff+skin)
    const int interval = static_cast<int>(std::floor(skin / ((cutoff + skin) * dgamma))) + 1;
    verlet_list<double> vl(skin);
    int rebuilds = 0;
    const int steps = 150; // the tilt stays below the flip threshold
    for (int k = 0; k < steps; ++k) {
      gdem::pair_vector list;
      const bool rebuilt = vl.update(p, cell, cutoff, false, list);
      CHECK(rebuilt == (k % interval == 0));
      rebuilds += rebuilt ? 1 : 0;
      mat3 h = cell.h();
      h(0, 1) += dgamma * h(1, 1);
      cell.set_h(h);
      REQUIRE(!cell.needs_flip(0.6));
    }
    CHECK(interval == 53);
    CHECK(rebuilds == (steps + interval - 1) / interval);
  }
  SUBCASE("nothing moves: one build; a forced update rebuilds") {
    gdem::triclinic_cell<double> cell(9.0, 9.0, 9.0);
    const auto p = random_points(g, 100);
    verlet_list<double> vl(skin);
    gdem::pair_vector list;
    for (int k = 0; k < 50; ++k)
      vl.update(p, cell, cutoff, false, list);
    CHECK(vl.rebuild_count() == 1);
    CHECK(vl.update(p, cell, cutoff, true, list));
    CHECK(vl.rebuild_count() == 2);
  }
}

TEST_CASE(
    "nested Verlet list: every touching pair of a polydisperse packing, steps and refilters") {
  // Radii in [0.4, 0.6] and the simulation's cutoff (twice the largest radius): the inner list
  // keeps pairs closer than R_i + R_j + inner_skin, so the check is on touching pairs, every step,
  // while particles move and the cell shears; the inner list is refiltered far more often than
  // the outer one is rebuilt, and much shorter than it.
  std::mt19937_64 g(77);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double skin = 0.3, inner = 0.04, dt = 0.05;
  gdem::triclinic_cell<double> cell(7.0, 7.5, 7.2);
  auto p = random_points(g, 420);
  for (auto& r : p.radius)
    r = 0.4 + 0.2 * u(g);
  const double cutoff = 2.0 * p.max_radius();
  const std::vector<vec3> v = gaussian_velocities(g, p.size(), 0.05);
  nested_verlet_list<double> nl(skin, inner);
  gdem::pair_vector list;
  std::size_t missing = 0, checked = 0, inner_sum = 0, outer_sum = 0;
  const std::size_t steps = 400;
  for (std::size_t k = 0; k < steps; ++k) {
    nl.update(p, cell, cutoff, k == 0, list);
    std::set<id_pair> found, reference;
    for (const auto& [i, j] : list)
      found.insert(std::minmax(p.id[i], p.id[j]));
    CHECK(found.size() == list.size()); // a half list
    for (std::size_t i = 0; i < p.size(); ++i)
      for (std::size_t j = i + 1; j < p.size(); ++j)
        if (cell.min_image(p.s[i], p.s[j]).norm() < p.radius[i] + p.radius[j])
          reference.insert(std::minmax(p.id[i], p.id[j]));
    for (const auto& pr : reference)
      missing += found.count(pr) ? 0 : 1;
    checked += reference.size();
    inner_sum += list.size();
    outer_sum += nl.outer_pairs().size();
    advance(p, cell, v, dt, 0.002); // simple shear, below the flip threshold over the run
  }
  INFO("touching pairs checked ", checked, ", inner refilters ", nl.inner_rebuild_count(),
       ", outer builds ", nl.rebuild_count());
  CHECK(missing == 0);
  CHECK(checked > 40000);
  CHECK(nl.inner_rebuild_count() > 3 * nl.rebuild_count());
  CHECK(nl.rebuild_count() >= 2);
  CHECK(2 * inner_sum < outer_sum); // the inner list is the short one
}

TEST_CASE("nested Verlet list rejects an inner skin outside [0, skin]") {
  CHECK_THROWS_WITH_AS(nested_verlet_list<double>(0.2, 0.3),
                       doctest::Contains("neighbour.inner_skin"), gdem::parameter_error);
  CHECK_THROWS_WITH_AS(nested_verlet_list<double>(0.2, -0.01),
                       doctest::Contains("neighbour.inner_skin"), gdem::parameter_error);
  CHECK_THROWS_WITH_AS(nested_verlet_list<double>(-0.1, 0.0), doctest::Contains("neighbour.skin"),
                       gdem::parameter_error);
}

TEST_CASE_TEMPLATE_DEFINE(
    "a declared motion bound changes no rebuild decision, only skips the test", S,
    declared_motion) {
  // The same moving, shearing system driven twice: once with note_motion(max reduced step) before
  // every update (as the simulation does), once without. The bound only lets exceeded() return
  // early when the exact test would also say "valid", so both see the same lists at every step.
  std::mt19937_64 g(21);
  const double cutoff = 1.1, dt = 0.05;
  gdem::triclinic_cell<double> cell(7.0, 6.5, 6.8);
  auto p = points_with_reach(g, 250, cutoff);
  const std::vector<vec3> v = gaussian_velocities(g, p.size(), 0.04);
  S with = test_strategy<S>(), without = test_strategy<S>();
  gdem::pair_vector la, lb;
  std::size_t steps_with_rebuild = 0;
  double ds_max = 0;
  for (int k = 0; k < 300; ++k) {
    if (k > 0)
      with.note_motion(ds_max);
    const bool ra = with.update(p, cell, cutoff, k == 0, la);
    const bool rb = without.update(p, cell, cutoff, k == 0, lb);
    CHECK(ra == rb);
    steps_with_rebuild += ra ? 1 : 0;
    if (ra)
      CHECK(la == lb);
    ds_max = advance(p, cell, v, dt, 0.001);
  }
  CHECK(with.rebuild_count() == without.rebuild_count());
  CHECK(steps_with_rebuild > 3);
  CHECK(steps_with_rebuild < 150); // most steps reuse the list
  // Without declared motion every update measures the displacements; with it, only those the
  // bound cannot decide, and a measure that finds the list valid tightens the bound.
  CHECK(without.displacement_tests() >= 299);
  CHECK(with.displacement_tests() < without.displacement_tests() / 2);
}
TEST_CASE_TEMPLATE_APPLY(declared_motion, gdem_test::verlet_strategies);

TEST_CASE_TEMPLATE_DEFINE("a measured displacement replaces a declared motion it disproves", S,
                          measured_displacement) {
  // Declared motion too large for the bound to decide: the update measures, finds nothing moved
  // and keeps the list; from then on the measured maximum (zero) is the bound, so a further
  // update with no motion declared decides without measuring again.
  std::mt19937_64 g(8);
  const double cutoff = 1.1;
  const gdem::triclinic_cell<double> cell(7.0, 6.5, 6.8);
  const auto p = points_with_reach(g, 200, cutoff);
  S nb = test_strategy<S>();
  gdem::pair_vector list;
  REQUIRE(nb.update(p, cell, cutoff, true, list));
  const std::size_t tests0 = nb.displacement_tests();
  nb.note_motion(0.03); // 2 ||H|| 0.03 > 0.4: more than any skin here
  CHECK_FALSE(nb.update(p, cell, cutoff, false, list));
  CHECK(nb.displacement_tests() == tests0 + 1);
  nb.note_motion(0.0);
  CHECK_FALSE(nb.update(p, cell, cutoff, false, list));
  CHECK(nb.displacement_tests() == tests0 + 1);
  // Motion not declared (positions set directly) is measured every time.
  CHECK_FALSE(nb.update(p, cell, cutoff, false, list));
  CHECK(nb.displacement_tests() == tests0 + 2);
}
TEST_CASE_TEMPLATE_APPLY(measured_displacement, gdem_test::verlet_strategies);

TEST_CASE_TEMPLATE_DEFINE("threads build the same lists", S, threaded_builds) {
  // The build splits the bins over the threads and joins their pairs in bin order: the lists
  // (and for the nested list its outer list) are identical, in order, for 1, 2 and 3 threads.
  std::mt19937_64 g(17);
  const double cutoff = 1.0, dt = 0.05;
  gdem::triclinic_cell<double> cell(14.5, 14.0, 14.8);
  auto p = points_with_reach(g, 4200, cutoff);
  const std::vector<vec3> v = gaussian_velocities(g, p.size(), 0.1);
  S one = test_strategy<S>(), two = test_strategy<S>(), three = test_strategy<S>();
  two.set_threads(2);
  three.set_threads(3);
  gdem::pair_vector l1, l2, l3;
  std::size_t builds = 0;
  for (int k = 0; k < 40; ++k) {
    const bool r1 = one.update(p, cell, cutoff, k == 0, l1);
    REQUIRE(r1 == two.update(p, cell, cutoff, k == 0, l2));
    REQUIRE(r1 == three.update(p, cell, cutoff, k == 0, l3));
    if (r1) {
      CHECK(l1 == l2);
      CHECK(l1 == l3);
      if constexpr (requires { one.outer_pairs(); }) {
        CHECK(one.outer_pairs() == two.outer_pairs());
        CHECK(one.outer_pairs() == three.outer_pairs());
      }
    }
    builds = one.rebuild_count();
    advance(p, cell, v, dt, 0.01);
  }
  CHECK(builds >= 3); // several builds, not only the first (linked_cells: every update)
  CHECK(one.rebuild_count() == two.rebuild_count());
}
TEST_CASE_TEMPLATE_APPLY(threaded_builds, gdem_test::threaded_strategies);

TEST_CASE("nested Verlet list: refiltered pairs keep their slots; threads give the same lists") {
  // previous_slots() after a refiltering names, for each new pair, the slot it had in the
  // previous inner list (the simulation moves histories by it); after an outer build it is null.
  // With two threads the refiltering is split over the outer list: the lists must be identical.
  std::mt19937_64 g(5);
  const double cutoff = 1.0, dt = 0.04;
  gdem::triclinic_cell<double> cell(14.5, 14.0, 14.8);
  auto p = points_with_reach(g, 3600, cutoff);
  const std::vector<vec3> v = gaussian_velocities(g, p.size(), 0.05);
  nested_verlet_list<double> one(0.3, 0.05), two(0.3, 0.05);
  two.set_threads(2);
  gdem::pair_vector l1, l2, previous;
  std::size_t refilters_checked = 0, kept = 0, fresh = 0;
  for (int k = 0; k < 80; ++k) {
    const std::size_t builds = one.rebuild_count();
    const bool r1 = one.update(p, cell, cutoff, k == 0, l1);
    const bool r2 = two.update(p, cell, cutoff, k == 0, l2);
    REQUIRE(r1 == r2);
    if (r1) {
      CHECK(l1 == l2);
      const auto* slots = one.previous_slots();
      CHECK((slots == nullptr) == (two.previous_slots() == nullptr));
      CHECK((slots == nullptr) == (one.rebuild_count() != builds)); // null after outer builds
      if (slots != nullptr) {
        REQUIRE(slots->size() == l1.size());
        std::set<std::pair<std::uint32_t, std::uint32_t>> before;
        for (const auto& pr : previous)
          before.insert({pr.i, pr.j});
        bool ok = true;
        for (std::size_t q = 0; q < l1.size(); ++q) {
          const std::uint32_t s = (*slots)[q];
          if (s == std::numeric_limits<std::uint32_t>::max()) {
            ok = ok && before.count({l1[q].i, l1[q].j}) == 0; // really new
            ++fresh;
          } else {
            ok = ok && s < previous.size() && previous[s] == l1[q];
            ++kept;
          }
        }
        CHECK(ok);
        ++refilters_checked;
      }
      previous = l1;
    }
    advance(p, cell, v, dt, 0.0);
  }
  INFO("refilters checked ", refilters_checked, ", kept ", kept, ", new ", fresh, ", outer pairs ",
       one.outer_pairs().size());
  CHECK(one.outer_pairs().size() >= 16384); // large enough for the threaded refiltering
  CHECK(refilters_checked >= 3);
  CHECK(kept > 10 * fresh);
  CHECK(fresh > 0);
}

namespace {
/// The verlet list with its motion hook misspelt: a strategy, but not motion_bounded.
struct misspelt_hook : verlet_list<double> {
  using verlet_list<double>::verlet_list;
  void note_motoin(double) noexcept {}
  void note_motion() = delete;
};
} // namespace

TEST_CASE("strategy capabilities are named concepts that a misspelt hook does not model") {
  CHECK(gdem::motion_bounded<verlet_list<double>>);
  CHECK(gdem::slot_tracking<nested_verlet_list<double>>);
  CHECK(gdem::threaded_build<linked_cells<double>>);
  CHECK_FALSE(gdem::motion_bounded<all_pairs<double>>);
  CHECK(gdem::neighbour_strategy<misspelt_hook>);
  CHECK_FALSE(gdem::motion_bounded<misspelt_hook>);
}

TEST_CASE_TEMPLATE("with unequal radii every strategy lists every touching pair; the nested list "
                   "only those within R_i + R_j + its inner skin",
                   S, all_pairs<double>, linked_cells<double>, verlet_list<double>,
                   nested_verlet_list<double>) {
  std::mt19937_64 g(77);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  S strategy = make_strategy<S>();
  constexpr bool nested = std::same_as<S, nested_verlet_list<double>>;
  std::size_t touching = 0, beyond_contact = 0;
  for (int system = 0; system < 20; ++system) {
    const gdem::triclinic_cell<double> cell(5.0, 5.5, 6.0);
    auto p = random_points(g, 150);
    for (auto& r : p.radius)
      r = 0.25 + 0.25 * u(g); // diameters 0.5 to 1
    const double cutoff = 2.0 * p.max_radius();
    gdem::pair_vector list;
    strategy.update(p, cell, cutoff, true, list);
    std::set<id_pair> listed;
    for (const auto& [i, j] : list) {
      listed.insert(std::minmax(p.id[i], p.id[j]));
      const double d = cell.min_image(p.s[i], p.s[j]).norm();
      if (nested) // the contract of the nested list: touching pairs plus its inner skin
        CHECK(d < std::min(cutoff, p.radius[i] + p.radius[j]) + 0.05 * (1 + 1e-12));
    }
    for (std::uint32_t i = 0; i < p.size(); ++i)
      for (std::uint32_t j = i + 1; j < p.size(); ++j) {
        const double d = cell.min_image(p.s[i], p.s[j]).norm();
        const double contact = p.radius[i] + p.radius[j];
        if (d < contact) {
          ++touching;
          CHECK(listed.count(std::minmax(p.id[i], p.id[j])) == 1);
        } else if (d < cutoff && d > contact + 0.05)
          beyond_contact += listed.count(std::minmax(p.id[i], p.id[j]));
      }
  }
  CHECK(touching > 300);
  if (nested)
    CHECK(beyond_contact == 0); // pairs within the cutoff but apart are not all listed
  else
    CHECK(beyond_contact > 0);
}
