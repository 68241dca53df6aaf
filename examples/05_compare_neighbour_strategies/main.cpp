// Example 05 — the same sheared packing with every neighbour strategy.
//
// A neighbour strategy decides only which pairs the force pass looks at, never the physics: from
// one dense start the four strategies must find the same touching pairs and the same motion (to
// round-off: pairs are summed in another order). A dilute random packing is compressed at an
// imposed isotropic rate to phi = 0.62 and relaxed; from there each strategy shears the packing
// at constant volume (dv_x/dy = 1e-3) for `steps` steps. The table shows the touching pairs at
// the end, the largest position difference from all_pairs (the reference: every pair tested),
// the list rebuilds and the wall-clock time per step (machine- and load-dependent).
//
//   05_compare_neighbour_strategies [particles] [steps]     (defaults 1000, 500)
#include <gdem/gdem.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

namespace {
using T = double;

struct outcome {
  gdem::particles<T> state;
  std::size_t contacts, rebuilds;
  double us_per_step;
};

template <class Neighbour>
outcome shear(const gdem::particles<T>& p, const gdem::triclinic_cell<T>& c,
              const gdem::hooke<T>& law, Neighbour nb, T dt, std::uint64_t steps) {
  gdem::simulation sim(p, c, law, gdem::constant_volume<T>(1e-3), nb, dt);
  const auto t0 = std::chrono::steady_clock::now();
  sim.run(steps);
  const std::chrono::duration<double, std::micro> us = std::chrono::steady_clock::now() - t0;
  return {sim.state(), sim.contact_count(), sim.neighbour().rebuild_count(),
          us.count() / double(steps)};
}

double max_difference(const gdem::particles<T>& a, const gdem::particles<T>& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    m = std::max(m, (a.s[i] - b.s[i]).cwiseAbs().maxCoeff());
  return m;
}
} // namespace

int main(int argc, char** argv) try {
  const std::size_t n = argc > 1 ? std::stoul(argv[1]) : 1000;
  const std::uint64_t steps = argc > 2 ? std::stoull(argv[2]) : 500;
  const auto cal = gdem::calibrate_hooke<T>(0.3);
  const gdem::hooke<T> law(gdem::to_hooke_params(cal));

  // Dense start: phi(t) = phi0 exp(3 rate t) up to 0.62 at an imposed isotropic compression
  // rate, then 2000 steps of relaxation at that volume.
  auto [p0, c0] = gdem::random_packing<T>({.particles = n, .volume_fraction = 0.3});
  const double rate = 2e-3, target = 0.62;
  const auto n_comp =
      static_cast<std::uint64_t>(std::ceil(std::log(target / 0.3) / (3 * rate * cal.dt)));
  gdem::simulation prep(p0, c0, law, gdem::imposed_rate<T>(-rate * gdem::mat3<T>::Identity()),
                        gdem::verlet_list<T>(0.2), cal.dt);
  prep.run(n_comp);
  prep.ensemble().set_velocity_gradient(gdem::mat3<T>::Zero());
  prep.run(2000);
  const auto& p = prep.state();
  const auto& c = prep.cell();

  std::printf("N = %zu at phi = %.3f, %zu touching pairs; %llu steps of shear per strategy\n\n", n,
              prep.solid_volume_fraction(), prep.contact_count(),
              static_cast<unsigned long long>(steps));
  const outcome ref = shear(p, c, law, gdem::all_pairs<T>{}, cal.dt, steps);
  const outcome lc = shear(p, c, law, gdem::linked_cells<T>{}, cal.dt, steps);
  const outcome vl = shear(p, c, law, gdem::verlet_list<T>(0.2), cal.dt, steps);
  const outcome nv = shear(p, c, law, gdem::nested_verlet_list<T>(0.2, 0.02), cal.dt, steps);
  std::printf("%-20s %9s %14s %9s %12s\n", "strategy", "touching", "max |ds| vs ref", "rebuilds",
              "us/step");
  auto row = [&](const char* name, const outcome& o) {
    std::printf("%-20s %9zu %14.2e %9zu %12.1f\n", name, o.contacts,
                max_difference(o.state, ref.state), o.rebuilds, o.us_per_step);
  };
  row("all_pairs", ref);
  row("linked_cells", lc);
  row("verlet_list", vl);
  row("nested_verlet_list", nv);
  const bool same =
      lc.contacts == ref.contacts && vl.contacts == ref.contacts && nv.contacts == ref.contacts;
  std::printf("\nsame touching pairs: %s\n", same ? "yes" : "NO");
  return same ? 0 : 1;
} catch (const std::exception& e) {
  std::fprintf(stderr, "05_compare_neighbour_strategies: %s\n", e.what());
  return 2;
}
