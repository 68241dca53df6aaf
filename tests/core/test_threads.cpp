// The force loop's execution strategies: threads (step_options::threads) are deterministic (the
// result depends on the force parts, not on the thread count or on which thread takes which part)
// and equal the serial result up to round-off; the vectorised batch path of
// lane laws equals the per-contact path; the nested Verlet list gives the physics of the plain one;
// spatial sorting keeps ids, histories and the physics.
#include "support/support.hpp"
#include "support/type_lists.hpp"

#include <gdem/contact/frictionless.hpp>
#include <gdem/contact/hertz_mindlin.hpp>
#include <gdem/contact/hooke.hpp>
#include <gdem/ensemble/constant_volume.hpp>
#include <gdem/neighbour/nested_verlet_list.hpp>
#include <gdem/neighbour/verlet_list.hpp>

#include <doctest/doctest.h>

#include <chrono>
#include <random>

#if defined(_OPENMP)
#include <omp.h>
#endif

namespace {

/// The state a simulation reaches in `steps` steps.
struct run_result {
  gdem::particles<double>::vec_array s, v, f;
  gdem::mat3<double> stress = gdem::mat3<double>::Zero();
};

/// make() constructed and stepped where the OpenMP runtime grants one thread (inside an active
/// parallel region, nesting off): a simulation configured for more threads runs every force part
/// on that one thread.
template <class Make>
run_result in_team_of_one(Make&& make, int steps) {
  run_result r;
#if defined(_OPENMP)
  const int levels = omp_get_max_active_levels();
  omp_set_max_active_levels(1); // a parallel region inside an active one gets one thread
#pragma omp parallel num_threads(2)
#pragma omp single
#endif
  {
    auto sim = make();
    for (int k = 0; k < steps; ++k)
      sim.step();
    r = {sim.state().s, sim.state().v, sim.state().f, sim.stress()};
  }
#if defined(_OPENMP)
  omp_set_max_active_levels(levels);
#endif
  return r;
}

/// Step every simulation `steps` times.
template <class... Sim>
void step_all(int steps, Sim&... sims) {
  for (int k = 0; k < steps; ++k)
    (sims.step(), ...);
}

auto sheared(unsigned threads, std::size_t sort_every, std::size_t n = 1500) {
  auto [p, c] = gdem_test::dense_packing({.n = n, .phi = 0.6, .seed = 3, .v = 0.01, .w = 0.01});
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

TEST_CASE("threads: the result depends on the force parts, not on the thread count") {
  // 3000 particles make 4 parts (625 each): 2, 3 and 4 threads share them differently (each
  // thread first takes its own block, then what the others have left) and must agree bitwise.
  auto a = sheared(2, 1, 3000), b = sheared(3, 1, 3000), c = sheared(4, 1, 3000),
       s = sheared(1, 1, 3000);
  for (int k = 0; k < 30; ++k) {
    a.step();
    b.step();
    c.step();
    s.step();
  }
  CHECK(a.force_parts() == 4);
  CHECK(b.force_parts() == 4);
  CHECK(c.force_parts() == 4);
  CHECK(s.force_parts() == 0);
  CHECK(s.force_blocks().empty());
  for (const auto* x : {&a, &b, &c}) { // each thread's block: contiguous, at least one part
    const auto& bl = x->force_blocks();
#if defined(_OPENMP)
    REQUIRE(bl.size() >= 2);
#endif
    if (bl.empty())
      continue;
    CHECK(bl.front() == 0);
    CHECK(bl.back() == x->force_parts());
    for (std::size_t t = 0; t + 1 < bl.size(); ++t)
      CHECK(bl[t] < bl[t + 1]);
  }
  bool same = true;
  double dmax = 0, fscale = 0;
  for (std::size_t i = 0; i < a.state().size(); ++i) {
    same = same && a.state().f[i] == b.state().f[i] && a.state().f[i] == c.state().f[i] &&
           a.state().v[i] == b.state().v[i] && a.state().v[i] == c.state().v[i] &&
           a.state().s[i] == b.state().s[i] && a.state().s[i] == c.state().s[i];
    dmax = std::max(dmax, (a.state().f[i] - s.state().f[i]).norm());
    fscale = std::max(fscale, s.state().f[i].norm());
  }
  CHECK(same);
  CHECK(a.stress() == b.stress());
  CHECK(a.stress() == c.stress());
  CHECK(dmax <= 1e-9 * fscale); // and the serial sums up to round-off
}

namespace {

/// A slab: a dense packing tiled k x k in x and y, one copy thick in z (each copy with its own
/// random velocities). Spatially sorted, its force parts (625 particles) are thinner than a layer
/// of bins, so particles near a part's bottom take forces from two or more lower parts.
template <class Law, class Nb = gdem::verlet_list<double>>
auto slab_with(unsigned threads, const Law& law, Nb nb = Nb(0.2), std::size_t k = 5) {
  auto [base, c0] = gdem_test::dense_packing({.n = 150, .phi = 0.6, .seed = 5});
  gdem::particles<double> p;
  std::mt19937_64 g(17);
  std::normal_distribution<double> gauss(0.0, 0.01);
  for (std::size_t ix = 0; ix < k; ++ix)
    for (std::size_t iy = 0; iy < k; ++iy)
      for (std::size_t i = 0; i < base.size(); ++i) {
        const gdem::vec3<double> s((base.s[i][0] + double(ix)) / double(k),
                                   (base.s[i][1] + double(iy)) / double(k), base.s[i][2]);
        p.add_with_mass(s, 2 * base.radius[i], base.mass[i],
                        gdem::vec3<double>(gauss(g), gauss(g), gauss(g)),
                        gdem::vec3<double>(gauss(g), gauss(g), gauss(g)));
      }
  gdem::mat3<double> h = c0.h();
  h(0, 0) *= double(k);
  h(1, 1) *= double(k);
  const auto cal = gdem::calibrate_hooke<double>(0.3);
  gdem::step_options<double> o;
  o.dt = cal.dt;
  o.threads = threads;
  o.sort_every = 1;
  return gdem::simulation(std::move(p), gdem::triclinic_cell<double>(h), law,
                          gdem::constant_volume<double>(0.01), std::move(nb), o);
}

auto slab(unsigned threads) {
  return slab_with(threads,
                   gdem::hooke<double>(gdem::to_hooke_params(gdem::calibrate_hooke<double>(0.3))));
}

} // namespace

TEST_CASE("threads: forces from several lower parts are summed in one order for any team") {
  // 3750 particles in 6 parts: with 2 threads (blocks of 3) most cross-part forces are written
  // directly, with 6 every one is deferred, and a team of one writes all of them directly. The
  // sums must agree bitwise, which fails if the deferred forces are not added in the canonical
  // (descending source part) order behind the direct ones.
  auto a = slab(2), b = slab(3), c = slab(6), s = slab(1);
  a.enable_timings(true);
  c.enable_timings(true);
  step_all(20, a, b, c, s);
  CHECK(a.force_parts() == 6);
  CHECK(b.force_parts() == 6);
  CHECK(c.force_parts() == 6);
#if defined(_OPENMP)
  // Two threads mix direct and deferred forces; six (one part each) defer every cross-part one.
  const auto& ta = a.timings();
  CHECK(ta.deferred_contacts > 0);
  CHECK(ta.deferred_contacts < c.timings().deferred_contacts);
  CHECK(ta.parted_contacts == c.timings().parted_contacts);
#endif
  const run_result one = in_team_of_one([] { return slab(2); }, 20); // all 6 parts on one thread
  const auto& f1 = one.f;
  const auto& v1 = one.v;
  const auto& stress1 = one.stress;
  bool same = f1.size() == a.state().size();
  double dmax = 0, fscale = 0;
  for (std::size_t i = 0; same && i < a.state().size(); ++i) {
    same = a.state().f[i] == b.state().f[i] && a.state().f[i] == c.state().f[i] &&
           a.state().f[i] == f1[i] && a.state().v[i] == b.state().v[i] &&
           a.state().v[i] == c.state().v[i] && a.state().v[i] == v1[i];
    dmax = std::max(dmax, (a.state().f[i] - s.state().f[i]).norm());
    fscale = std::max(fscale, s.state().f[i].norm());
  }
  CHECK(same);
  CHECK(a.stress() == c.stress());
  CHECK(a.stress() == stress1);
  CHECK(dmax <= 1e-9 * fscale);
}

TEST_CASE("threads: a copied, assigned or moved simulation steps as the original") {
  // The parts are claimed per pass by epoch; a copy must not inherit claims that make it skip
  // parts (it would silently miss the drift or forces of whole particle ranges).
  auto a = sheared(2, 1, 3000);
  a.refresh(); // two claim epochs, a step takes three: b's last claims are a's next epoch
  auto b = sheared(2, 1, 3000);
  b.step();
  REQUIRE(a.force_parts() == b.force_parts());
  b = a;
  auto c = a;
  auto d = std::move(c);
  c = a; // a moved-from simulation, assigned again
  for (int k = 0; k < 3; ++k) {
    a.step();
    b.step();
    c.step();
    d.step();
  }
  bool same = true;
  for (std::size_t i = 0; i < a.state().size(); ++i)
    for (const auto* x : {&b, &c, &d})
      same = same && x->state().s[i] == a.state().s[i] && x->state().v[i] == a.state().v[i] &&
             x->state().f[i] == a.state().f[i];
  CHECK(same);
  CHECK(b.stress() == a.stress());
  CHECK(d.stress() == a.stress());
}

TEST_CASE("threads: a smaller team than requested gives the full team's result") {
  // Inside another parallel region (nesting off) the runtime gives one thread: a simulation
  // configured for two must then run every force part on that thread, bitwise as two would,
  // and lose no particle.
  auto s = sheared(2, 0);
  for (int k = 0; k < 20; ++k)
    s.step();
  // Constructed and stepped where only one thread is available.
  const run_result a = in_team_of_one([] { return sheared(2, 0); }, 20);
  bool same = a.f.size() == s.state().size();
  for (std::size_t i = 0; same && i < a.f.size(); ++i)
    same = a.f[i] == s.state().f[i] && a.v[i] == s.state().v[i] && a.s[i] == s.state().s[i];
  CHECK(same);
  CHECK(a.stress == s.stress());
}

TEST_CASE("threads: the blocks of parts follow the shares the threads take") {
  std::vector<std::size_t> bounds, ran{8, 8};
  std::vector<double> share;
  gdem::detail::adapt_blocks(bounds, share, ran, 16); // first call: equal blocks
  CHECK(bounds == std::vector<std::size_t>{0, 8, 16});
  // Thread 0 persistently takes 10 of 16 parts (it is the faster core): its block grows to 10.
  ran = {10, 6};
  for (int k = 0; k < 40; ++k)
    gdem::detail::adapt_blocks(bounds, share, ran, 16);
  CHECK(bounds == std::vector<std::size_t>{0, 10, 16});
  // Shares flickering between 9 and 10 parts (smoothed: 9.4-9.6, which rounds to 9 half the
  // time) do not move the boundary back and forth (hysteresis).
  for (int k = 0; k < 40; ++k) {
    ran = k % 2 ? std::vector<std::size_t>{10, 6} : std::vector<std::size_t>{9, 7};
    gdem::detail::adapt_blocks(bounds, share, ran, 16);
    REQUIRE(bounds == std::vector<std::size_t>{0, 10, 16});
  }
  // A thread that takes nothing keeps one part; three threads, one twice as fast.
  ran = {16, 0};
  for (int k = 0; k < 40; ++k)
    gdem::detail::adapt_blocks(bounds, share, ran, 16);
  CHECK(bounds == std::vector<std::size_t>{0, 15, 16});
  ran = {8, 4, 4};
  for (int k = 0; k < 40; ++k)
    gdem::detail::adapt_blocks(bounds, share, ran, 16);
  CHECK(bounds == std::vector<std::size_t>{0, 8, 12, 16});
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

namespace {

/// A lane law with its lanes hidden: the force loop must take the per-contact path.
template <class Law>
struct per_contact : Law {
  using Law::Law;
  struct hidden {};
  void evaluate_lane(hidden) const; // hides Law::evaluate_lane (never called, never defined)
};
static_assert(gdem::lane_contact_law<gdem::hooke<double>>);
static_assert(gdem::lane_contact_law<gdem::hertz_mindlin<double>>);
static_assert(gdem::lane_contact_law<gdem::frictionless<double>>);
static_assert(!gdem::lane_contact_law<per_contact<gdem::hooke<double>>>);

template <class Law, class Nb>
auto sheared_with(const Law& law, const Nb& nb) {
  auto [p, c] = gdem_test::dense_packing({.n = 600, .phi = 0.62, .seed = 11, .v = 0.02, .w = 0.02});
  const auto cal = gdem::calibrate_hooke<double>(0.3);
  return gdem::simulation(p, c, law, gdem::constant_volume<double>(0.02), nb, cal.dt);
}

} // namespace

TEST_CASE_TEMPLATE_DEFINE("vectorised contact batches equal the per-contact path", Law,
                          lane_batches) {
  const Law law = gdem_test::damped_friction_law<Law>();
  const per_contact<Law> scalar_law(law.parameters());
  auto a = sheared_with(law, gdem::verlet_list<double>(0.2));
  auto b = sheared_with(scalar_law, gdem::verlet_list<double>(0.2));
  REQUIRE(a.contact_count() > 3 * 64); // several batches per pass
  for (int k = 0; k < 40; ++k) {
    a.step();
    b.step();
  }
  double df = 0, fscale = 0, dv = 0, vscale = 0;
  for (std::size_t i = 0; i < a.state().size(); ++i) {
    df = std::max(df, (a.state().f[i] - b.state().f[i]).norm());
    fscale = std::max(fscale, a.state().f[i].norm());
    dv = std::max(dv, (a.state().w[i] - b.state().w[i]).norm() +
                          (a.state().v[i] - b.state().v[i]).norm());
    vscale = std::max(vscale, a.state().v[i].norm());
  }
  CHECK(df <= 1e-12 * fscale);
  CHECK(dv <= 1e-12 * vscale);
  CHECK((a.contact_virial() - b.contact_virial()).norm() <= 1e-12 * a.contact_virial().norm());
  CHECK(a.contact_count() == b.contact_count());
  if constexpr (Law::has_history) {
    double dh = 0, hscale = 0;
    for (std::size_t k = 0; k < a.history().values().size(); ++k) {
      dh = std::max(dh, (a.history().values()[k] - b.history().values()[k]).norm());
      hscale = std::max(hscale, a.history().values()[k].norm());
    }
    CHECK(hscale > 0);
    CHECK(dh <= 1e-12 * hscale);
  }
}
TEST_CASE_TEMPLATE_APPLY(lane_batches, gdem_test::all_laws);

TEST_CASE("nested Verlet list: the physics of the plain Verlet list") {
  const auto law = gdem_test::damped_friction_law<gdem::hooke<double>>();
  auto a = sheared_with(law, gdem::verlet_list<double>(0.2));
  auto b = sheared_with(law, gdem::nested_verlet_list<double>(0.2, 0.02));
  for (int k = 0; k < 300; ++k) {
    a.step();
    b.step();
  }
  CHECK(b.neighbour().inner_rebuild_count() > b.neighbour().rebuild_count());
  CHECK(b.pairs().size() < a.pairs().size()); // the inner list is the short one
  CHECK(a.contact_count() == b.contact_count());
  // Same slots (no sorting), different list order: equal up to re-associated sums.
  double dv = 0, vscale = 0;
  for (std::size_t i = 0; i < a.state().size(); ++i) {
    dv = std::max(dv, (a.state().v[i] - b.state().v[i]).norm());
    vscale = std::max(vscale, a.state().v[i].norm());
  }
  CHECK(dv <= 1e-8 * vscale);
  CHECK((a.stress() - b.stress()).norm() <= 1e-8 * a.stress().norm());
}

namespace {

/// Hooke's law one contact at a time, slowed down on thread 1 of a team: the other thread then
/// finishes its block first and takes parts from the bottom of thread 1's.
struct slow_on_thread_1 : per_contact<gdem::hooke<double>> {
  using per_contact<gdem::hooke<double>>::per_contact;
  gdem::contact_result<double> evaluate(const gdem::contact_geometry<double>& g,
                                        gdem::vec3<double>& u, double dt) const {
#if defined(_OPENMP)
    if (omp_get_thread_num() == 1) {
      const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(2);
      while (std::chrono::steady_clock::now() < until) {
      }
    }
#endif
    return gdem::hooke<double>::evaluate(g, u, dt);
  }
};

} // namespace

TEST_CASE("threads: parts taken from a slow thread's block give the same sums") {
  // A taken part writes only into itself and defers the rest; the owner's direct writes must
  // then still come in the canonical order. Thread 1 is slowed down, so thread 0 takes parts
  // from its block (and the blocks move towards thread 0); the result must equal, bitwise, that
  // of a team of one, which writes everything directly and takes nothing.
  const slow_on_thread_1 law(gdem::to_hooke_params(gdem::calibrate_hooke<double>(0.3)));
  auto a = slab_with(2, law);
  step_all(20, a);
  const run_result one = in_team_of_one([&] { return slab_with(2, law); }, 20);
  const auto& f1 = one.f;
  const auto& v1 = one.v;
#if defined(_OPENMP)
  // Thread 0 ran more than its first half of the 6 parts, so it took some of thread 1's.
  REQUIRE(a.force_blocks().size() == 3);
  CHECK(a.force_blocks()[1] > 3);
#endif
  bool same = f1.size() == a.state().size();
  for (std::size_t i = 0; same && i < f1.size(); ++i)
    same = a.state().f[i] == f1[i] && a.state().v[i] == v1[i];
  CHECK(same);
}

namespace {

/// The Verlet list with every pair whose indices have an odd sum stored the other way round
/// (j < i in row i): the force pass cannot then rely on forces coming from lower parts only.
struct unordered_verlet_list : gdem::verlet_list<double> {
  using gdem::verlet_list<double>::verlet_list;
  bool update(const gdem::particles<double>& p, const gdem::triclinic_cell<double>& c,
              double cutoff, bool force, gdem::pair_vector& out) {
    const bool rebuilt = gdem::verlet_list<double>::update(p, c, cutoff, force, out);
    if (rebuilt)
      for (auto& pr : out)
        if ((pr.i + pr.j) % 2 == 1)
          std::swap(pr.i, pr.j);
    return rebuilt;
  }
};

} // namespace

TEST_CASE("threads: a list with pairs both ways round gives the same sums for any team") {
  const gdem::hooke<double> law(gdem::to_hooke_params(gdem::calibrate_hooke<double>(0.3)));
  const unordered_verlet_list nb(0.2);
  auto a = slab_with(2, law, nb), b = slab_with(3, law, nb), c = slab_with(6, law, nb),
       s = slab_with(1, law, nb);
  auto o = slab_with(2, law); // the ordered list
  step_all(20, a, b, c, s, o);
  REQUIRE(a.force_parts() == 6);
  std::size_t reversed = 0;
  for (const auto& pr : a.pairs())
    reversed += pr.j < pr.i ? 1 : 0;
  CHECK(reversed > a.pairs().size() / 4);
  const run_result one = in_team_of_one([&] { return slab_with(2, law, nb); }, 20);
  const auto& f1 = one.f;
  const auto& v1 = one.v;
  bool same = f1.size() == a.state().size();
  double dmax = 0, fscale = 0;
  for (std::size_t i = 0; same && i < f1.size(); ++i) {
    same = a.state().f[i] == b.state().f[i] && a.state().f[i] == c.state().f[i] &&
           a.state().f[i] == f1[i] && a.state().v[i] == b.state().v[i] &&
           a.state().v[i] == c.state().v[i] && a.state().v[i] == v1[i];
    // The serial and the ordered runs: the same up to round-off.
    for (const gdem::particles<double>* x : {&s.state(), &o.state()}) {
      dmax = std::max(dmax, (a.state().f[i] - x->f[i]).norm());
      fscale = std::max(fscale, x->f[i].norm());
    }
  }
  CHECK(same);
  CHECK(a.stress() == c.stress());
  CHECK(dmax <= 1e-9 * fscale);
}
