// Micro-benchmark: cost of one contact-law evaluation (ns per contact), with and without history.
#include <gdem/gdem.hpp>

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

namespace {

template <class Law>
void bm_contact(benchmark::State& state, Law law) {
  using T = typename Law::scalar_type;
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<T> u(-1, 1);
  std::vector<gdem::contact_geometry<T>> geo(1024);
  for (auto& g : geo) {
    g.n = gdem::vec3<T>(u(gen), u(gen), u(gen)).normalized();
    g.delta = T(1e-4) * (T(1) + u(gen));
    g.dist = T(1) - g.delta;
    g.ri = g.rj = T(0.5);
    g.meff = T(0.5);
    g.vij = gdem::vec3<T>(u(gen), u(gen), u(gen)) * T(1e-3);
    g.wi = gdem::vec3<T>(u(gen), u(gen), u(gen)) * T(1e-3);
    g.wj = gdem::vec3<T>(u(gen), u(gen), u(gen)) * T(1e-3);
  }
  std::vector<typename Law::history_type> h(geo.size(), gdem::contact_history<Law>::zero());
  for (auto _ : state) {
    for (std::size_t k = 0; k < geo.size(); ++k) {
      auto r = law.evaluate(geo[k], h[k], T(0.0446));
      benchmark::DoNotOptimize(r);
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * geo.size()));
}

const auto cal = gdem::calibrate_hooke<double>();

} // namespace

BENCHMARK_CAPTURE(bm_contact, hooke_history, gdem::hooke<double>(gdem::to_hooke_params(cal)));
BENCHMARK_CAPTURE(bm_contact, frictionless,
                  gdem::frictionless<double>(gdem::frictionless<double>::params{1.0, cal.gamma_n}));
BENCHMARK_CAPTURE(bm_contact, hertz_mindlin,
                  gdem::hertz_mindlin<double>(gdem::hertz_mindlin<double>::params{
                      1.0, 1.0, cal.gamma_n, cal.gamma_t, 0.3}));

BENCHMARK_MAIN();
