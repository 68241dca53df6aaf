// Example 07 — an ensemble written outside the library: a viscous drag on the peculiar
// velocities (viscous_drag.hpp) on top of simple shear at constant volume.
//
// 1000 spheres at phi = 0.3 with random velocities are sheared at a rate 1e-3 with the paper's
// frictional Hooke law, once with a drag of time constant tau = 20 and once without. The drag
// removes the initial agitation on the time scale tau/2 of the kinetic energy; without it only
// the collisions do. Prints the kinetic energy per particle and the shear stress.
//
//   custom_ensemble [steps]      (default 2000)
#include "viscous_drag.hpp"

#include <gdem/gdem.hpp>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <random>
#include <string>

static_assert(gdem::acts_on_particles<viscous_drag<gdem::constant_volume<double>>>);

namespace {
template <class Ensemble>
void run(const char* label, const Ensemble& ens, std::uint64_t steps) {
  auto [p, cell] = gdem::random_packing<double>({.particles = 1000, .volume_fraction = 0.3});
  std::mt19937_64 g(11);
  std::normal_distribution<double> gauss(0.0, 0.05);
  for (auto& v : p.v)
    v = gdem::vec3<double>(gauss(g), gauss(g), gauss(g));
  const auto cal = gdem::calibrate_hooke<double>();
  gdem::simulation sim(p, cell, gdem::hooke<double>(gdem::to_hooke_params(cal)), ens,
                       gdem::verlet_list<double>{0.2}, cal.dt);
  std::printf("%s\n  %8s %12s %12s\n", label, "step", "KE/particle", "sigma_xy");
  for (int q = 0; q <= 4; ++q) {
    if (q > 0)
      sim.run(steps / 4);
    std::printf("  %8llu %12.3e %12.3e\n", static_cast<unsigned long long>(sim.step_count()),
                sim.translational_energy() / double(sim.state().size()), sim.stress()(0, 1));
  }
}
} // namespace

int main(int argc, char** argv) try {
  const std::uint64_t steps = argc > 1 ? std::stoull(argv[1]) : 2000;
  const gdem::constant_volume<double> shear(1e-3);
  run("with viscous drag (tau = 20):", viscous_drag(shear, 20.0), steps);
  run("without drag:", shear, steps);
  return EXIT_SUCCESS;
} catch (const std::exception& e) {
  std::fprintf(stderr, "custom_ensemble: %s\n", e.what());
  return EXIT_FAILURE;
}
