// Micro-benchmarks of every policy on a dense sheared state (phi ~ 0.58, mu_s = 0.3), N = 2000 and
// 10000 (figures in docs/performance.md):
//   contact laws      ns per contact evaluation, with and without history;
//   neighbour         list build per particle (linked cells; all-pairs at N = 2000 only) and one
//                     force pass (traversal) per particle for each strategy;
//   ensembles         one full step per particle for each ensemble.
// The dense state is prepared once per N by a short frictionless compression plus shear, or loaded
// from $GDEM_BENCH_STATE_DIR/state_N<N>.txt (gdem::io checkpoint, e.g. from shear_throughput
// --state) when that file exists.
#include <gdem/gdem.hpp>
#include <gdem/io/checkpoint.hpp>

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>
#include <vector>

namespace {

using T = double;
const auto cal = gdem::calibrate_hooke<T>(0.3);

gdem::io::checkpoint<T> dense_state(std::size_t n) {
  static std::map<std::size_t, gdem::io::checkpoint<T>> cache;
  if (auto it = cache.find(n); it != cache.end())
    return it->second;
  if (const char* dir = std::getenv("GDEM_BENCH_STATE_DIR")) {
    const auto f = std::filesystem::path(dir) / ("state_N" + std::to_string(n) + ".txt");
    if (std::filesystem::exists(f))
      return cache[n] = gdem::io::read_checkpoint<T>(f.string());
  }
  auto [p, c] = gdem::random_packing<T>({.particles = n, .volume_fraction = 0.1, .seed = 42});
  const T phi0 = p.total_solid_volume() / c.volume();
  const std::uint64_t steps = 6000;
  const T rate = std::log(0.58 / phi0) / (3 * T(steps) * cal.dt);
  auto c0 = cal;
  c0.mu_s = 0;
  gdem::simulation comp(p, c, gdem::hooke<T>(gdem::to_hooke_params(c0)),
                        gdem::imposed_rate<T>(-rate * gdem::mat3<T>::Identity()),
                        gdem::verlet_list<T>(0.2), cal.dt);
  comp.run(steps);
  gdem::simulation shear(comp.state(), comp.cell(), gdem::hooke<T>(gdem::to_hooke_params(cal)),
                         gdem::constant_volume<T>(8.68e-4), gdem::verlet_list<T>(0.2), cal.dt);
  shear.run(4000);
  return cache[n] = {shear.state(), shear.cell(), 0, 0};
}

template <class Law>
void bm_contact(benchmark::State& state, Law law) {
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<T> u(-1, 1);
  std::vector<gdem::contact_geometry<T>> geo(1024);
  for (auto& g : geo) {
    g.n = gdem::vec3<T>(u(gen), u(gen), u(gen)).normalized();
    g.delta = T(1e-4) * (T(1) + u(gen));
    g.dist = T(1) - g.delta;
    g.ri = g.rj = T(0.5);
    g.inv_rsum = 1.0 / (g.ri + g.rj);
    g.meff = T(0.5);
    g.vij = gdem::vec3<T>(u(gen), u(gen), u(gen)) * T(1e-3);
    g.wi = gdem::vec3<T>(u(gen), u(gen), u(gen)) * T(1e-3);
    g.wj = gdem::vec3<T>(u(gen), u(gen), u(gen)) * T(1e-3);
  }
  std::vector<typename Law::history_type> h(geo.size(), gdem::contact_history<Law>::zero());
  for (auto _ : state)
    for (std::size_t k = 0; k < geo.size(); ++k) {
      auto r = law.evaluate(geo[k], h[k], cal.dt);
      benchmark::DoNotOptimize(r);
    }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * geo.size()));
  state.SetLabel("items = contacts");
}

/// The vectorised path: evaluate_lane over a structure-of-arrays batch, as the force loop does.
template <class Law>
void bm_lanes(benchmark::State& state, Law law) {
  constexpr std::size_t B = 64;
  struct soa {
    alignas(64) T nx[B], ny[B], nz[B], dist[B], delta[B], r[B], me[B], vx[B], vy[B], vz[B];
    alignas(64) T wx[B], wy[B], wz[B], ux[B], uy[B], uz[B], fx[B], fy[B], fz[B], tx[B], fn[B];
  };
  static soa b; // static: 16 KiB, off the stack
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<T> u(-1, 1);
  for (std::size_t q = 0; q < B; ++q) {
    const gdem::vec3<T> n = gdem::vec3<T>(u(gen), u(gen), u(gen)).normalized();
    b.nx[q] = n[0], b.ny[q] = n[1], b.nz[q] = n[2];
    b.delta[q] = T(1e-4) * (T(1) + u(gen));
    b.dist[q] = T(1) - b.delta[q];
    b.r[q] = T(0.5), b.me[q] = T(0.5);
    b.vx[q] = T(1e-3) * u(gen), b.vy[q] = T(1e-3) * u(gen), b.vz[q] = T(1e-3) * u(gen);
    b.wx[q] = T(1e-3) * u(gen), b.wy[q] = T(1e-3) * u(gen), b.wz[q] = T(1e-3) * u(gen);
    b.ux[q] = b.uy[q] = b.uz[q] = 0;
  }
  for (auto _ : state) {
    for (std::size_t q = 0; q < B; ++q) {
      gdem::contact_lane<T> c{};
      c.nx = b.nx[q], c.ny = b.ny[q], c.nz = b.nz[q], c.dist = b.dist[q], c.delta = b.delta[q];
      c.ri = c.rj = b.r[q], c.inv_rsum = T(1) / (T(2) * b.r[q]), c.meff = b.me[q];
      c.vx = b.vx[q], c.vy = b.vy[q], c.vz = b.vz[q];
      c.wix = b.wx[q], c.wiy = b.wy[q], c.wiz = b.wz[q], c.wjx = -b.wx[q], c.wjy = -b.wy[q],
      c.wjz = -b.wz[q];
      c.ux = b.ux[q], c.uy = b.uy[q], c.uz = b.uz[q];
      law.evaluate_lane(c, cal.dt);
      b.ux[q] = c.ux, b.uy[q] = c.uy, b.uz[q] = c.uz;
      b.fx[q] = c.fx, b.fy[q] = c.fy, b.fz[q] = c.fz, b.tx[q] = c.tix, b.fn[q] = c.fn;
    }
    benchmark::DoNotOptimize(b.fx);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * B));
  state.SetLabel("items = contacts");
}

template <class Neighbour>
void bm_build(benchmark::State& state, Neighbour nb) {
  const auto ck = dense_state(static_cast<std::size_t>(state.range(0)));
  gdem::pair_vector out;
  for (auto _ : state) {
    nb.update(ck.p, ck.cell, T(2) * ck.p.max_radius(), true, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * ck.p.size()));
  state.counters["pairs"] = double(out.size());
  state.SetLabel("items = particles");
}

/// The outer builds on `threads` OpenMP threads (wall time; the list is the same for every count).
template <class Neighbour>
void bm_build_threads(benchmark::State& state, Neighbour nb) {
  nb.set_threads(static_cast<unsigned>(state.range(1)));
  bm_build(state, nb);
}

template <class Neighbour>
void bm_traverse(benchmark::State& state, Neighbour nb) {
  const auto ck = dense_state(static_cast<std::size_t>(state.range(0)));
  gdem::simulation sim(ck.p, ck.cell, gdem::hooke<T>(gdem::to_hooke_params(cal)),
                       gdem::constant_volume<T>(8.68e-4), nb, cal.dt);
  for (auto _ : state)
    sim.compute_forces(); // the list is kept: only the traversal (and the skin check) is timed
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * ck.p.size()));
  state.counters["pairs"] = double(sim.pairs().size());
  state.SetLabel("items = particles");
}

template <class Ensemble, class Neighbour = gdem::nested_verlet_list<T>>
void bm_step(benchmark::State& state, Ensemble ens, Neighbour nb = Neighbour(0.2, 0.02)) {
  const auto ck = dense_state(static_cast<std::size_t>(state.range(0)));
  if constexpr (requires { ens.for_particles(std::size_t{}); })
    ens.for_particles(ck.p.size());
  gdem::step_options<T> so;
  so.dt = cal.dt;
  so.sort_every = 8; // as gdem-run and shear_throughput
  gdem::simulation sim(ck.p, ck.cell, gdem::hooke<T>(gdem::to_hooke_params(cal)), ens, nb, so);
  for (auto _ : state)
    sim.step();
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * ck.p.size()));
  state.counters["Z"] = 2.0 * double(sim.contact_count()) / double(ck.p.size());
  state.SetLabel("items = particle-steps");
}

/// constant_stress held at the state's own stress (p and tau measured on it), so that the state
/// stays statistically the one constant_volume shears: the difference is the ensemble's cost, not
/// a change of contact network (an imposed p above the state's compresses it: more contacts).
void bm_step_stress_matched(benchmark::State& state) {
  const auto ck = dense_state(static_cast<std::size_t>(state.range(0)));
  gdem::simulation probe(ck.p, ck.cell, gdem::hooke<T>(gdem::to_hooke_params(cal)),
                         gdem::constant_volume<T>(8.68e-4), gdem::nested_verlet_list<T>(0.2, 0.02),
                         cal.dt);
  gdem::constant_stress<T> ens(
      gdem::stress_control<T>{probe.pressure(), -probe.stress()(0, 1), 0, 0});
  ens.for_particles(ck.p.size());
  gdem::step_options<T> so;
  so.dt = cal.dt;
  so.sort_every = 8;
  gdem::simulation sim(ck.p, ck.cell, gdem::hooke<T>(gdem::to_hooke_params(cal)), ens,
                       gdem::nested_verlet_list<T>(0.2, 0.02), so);
  for (auto _ : state)
    sim.step();
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * ck.p.size()));
  state.counters["Z"] = 2.0 * double(sim.contact_count()) / double(ck.p.size());
  state.SetLabel("items = particle-steps");
}

} // namespace

BENCHMARK_CAPTURE(bm_contact, hooke_history, gdem::hooke<T>(gdem::to_hooke_params(cal)));
BENCHMARK_CAPTURE(bm_lanes, hooke_history_batch, gdem::hooke<T>(gdem::to_hooke_params(cal)));
BENCHMARK_CAPTURE(bm_lanes, hertz_mindlin_history_batch,
                  gdem::hertz_mindlin<T>(gdem::hertz_mindlin<T>::params{1.0, 1.0, cal.gamma_n,
                                                                        cal.gamma_t, 0.3}));
BENCHMARK_CAPTURE(bm_contact, frictionless_no_history,
                  gdem::frictionless<T>(gdem::frictionless<T>::params{1.0, cal.gamma_n}));
BENCHMARK_CAPTURE(bm_contact, hertz_mindlin_history,
                  gdem::hertz_mindlin<T>(gdem::hertz_mindlin<T>::params{1.0, 1.0, cal.gamma_n,
                                                                        cal.gamma_t, 0.3}));

BENCHMARK_CAPTURE(bm_build, linked_cells, gdem::linked_cells<T>{})->Arg(2000)->Arg(10000);
BENCHMARK_CAPTURE(bm_build, verlet_list, gdem::verlet_list<T>(0.2))->Arg(2000)->Arg(10000);
BENCHMARK_CAPTURE(bm_build, nested_verlet_list, gdem::nested_verlet_list<T>(0.2, 0.02))
    ->Arg(2000)
    ->Arg(10000);
BENCHMARK_CAPTURE(bm_build_threads, verlet_list, gdem::verlet_list<T>(0.2))
    ->Args({10000, 1})
    ->Args({10000, 2})
    ->UseRealTime();
BENCHMARK_CAPTURE(bm_build_threads, nested_verlet_list, gdem::nested_verlet_list<T>(0.2, 0.02))
    ->Args({10000, 1})
    ->Args({10000, 2})
    ->UseRealTime();
BENCHMARK_CAPTURE(bm_build_threads, linked_cells, gdem::linked_cells<T>{})
    ->Args({10000, 1})
    ->Args({10000, 2})
    ->UseRealTime();
BENCHMARK_CAPTURE(bm_build, all_pairs, gdem::all_pairs<T>{})->Arg(2000);

BENCHMARK_CAPTURE(bm_traverse, verlet_list, gdem::verlet_list<T>(0.2))->Arg(2000)->Arg(10000);
BENCHMARK_CAPTURE(bm_traverse, nested_verlet_list, gdem::nested_verlet_list<T>(0.2, 0.02))
    ->Arg(2000)
    ->Arg(10000);
BENCHMARK_CAPTURE(bm_traverse, linked_cells_every_step, gdem::linked_cells<T>{})
    ->Arg(2000)
    ->Arg(10000);

BENCHMARK_CAPTURE(bm_step, constant_volume, gdem::constant_volume<T>(8.68e-4))
    ->Arg(2000)
    ->Arg(10000);
BENCHMARK_CAPTURE(bm_step, constant_stress,
                  gdem::constant_stress<T>(gdem::stress_control<T>{1e-4, 0.45e-4, 0, 0}))
    ->Arg(2000)
    ->Arg(10000);
BENCHMARK_CAPTURE(bm_step, pressure_shear_rate,
                  gdem::pressure_shear_rate<T>(gdem::stress_control<T>{1e-4, 0, 0, 8.68e-4}))
    ->Arg(2000)
    ->Arg(10000);
BENCHMARK_CAPTURE(bm_step, fixed_cell, gdem::fixed_cell<T>{})->Arg(2000)->Arg(10000);
BENCHMARK(bm_step_stress_matched)->Arg(2000)->Arg(10000);
BENCHMARK_CAPTURE(bm_step, constant_volume_verlet_list, gdem::constant_volume<T>(8.68e-4),
                  gdem::verlet_list<T>(0.2))
    ->Arg(2000)
    ->Arg(10000);

BENCHMARK_MAIN();
