// Example 06 — a contact law written outside the library: cohesive spheres (cohesive_spring.hpp).
//
// A dilute gas of 500 spheres at phi = 0.1 in a fixed periodic cell, with random velocities, run
// with the cohesive law and with the same law without cohesion (f_c = 0). Dissipative collisions
// cool both gases; with cohesion the spheres also stick into clusters, so many more pairs stay
// within the law's reach. Prints the interacting pairs per particle and the kinetic energy.
//
//   custom_contact_law [steps]      (default 4000)
#include "cohesive_spring.hpp"

#include <gdem/gdem.hpp>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <random>
#include <string>

namespace {
template <class Law>
void run(const char* label, const Law& law, std::uint64_t steps) {
  auto [p, cell] = gdem::random_packing<double>({.particles = 500, .volume_fraction = 0.1});
  std::mt19937_64 g(7);
  std::normal_distribution<double> gauss(0.0, 0.02);
  for (auto& v : p.v)
    v = gdem::vec3<double>(gauss(g), gauss(g), gauss(g));
  gdem::simulation sim(p, cell, law, gdem::fixed_cell<double>{}, gdem::verlet_list<double>{0.2},
                       0.05);
  std::printf("%s\n  %8s %14s %12s\n", label, "step", "pairs/particle", "KE/particle");
  for (int q = 0; q <= 4; ++q) {
    if (q > 0)
      sim.run(steps / 4);
    const double n = double(sim.state().size());
    std::printf("  %8llu %14.3f %12.3e\n", static_cast<unsigned long long>(sim.step_count()),
                2.0 * double(sim.contact_count()) / n, sim.translational_energy() / n);
  }
}
} // namespace

int main(int argc, char** argv) try {
  const std::uint64_t steps = argc > 1 ? std::stoull(argv[1]) : 4000;
  cohesive_spring<double> sticky;
  run("cohesive (f_c = 1e-3 kn a, d_c = 0.05 a):", sticky, steps);
  cohesive_spring<double> plain = sticky;
  plain.f_c = 0.0;
  run("without cohesion (f_c = 0):", plain, steps);
  return EXIT_SUCCESS;
} catch (const std::exception& e) {
  std::fprintf(stderr, "custom_contact_law: %s\n", e.what());
  return EXIT_FAILURE;
}
