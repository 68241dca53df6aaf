// Example 06 — a contact law written outside the library: cohesive spheres (cohesive_spring.hpp).
//
// A dilute gas of 500 spheres at phi = 0.1 in a fixed periodic cell, with random velocities, run
// with the cohesive law and with the same law without cohesion (f_c = 0). Dissipative collisions
// cool both gases; with cohesion the spheres also stick into clusters, so many more pairs stay
// within the law's reach. Prints the interacting pairs per particle and the kinetic energy.
// With an output folder, the cohesive run also writes gdem-run's thermo.csv (a row every 20
// steps), dump.lammpstrj (a frame every steps/4) and summary.json, through the installed run layer.
//
//   custom_contact_law [steps] [output folder]      (default 4000, no files)
#include "cohesive_spring.hpp"

#include <gdem/gdem.hpp>
#include <gdem/io/files.hpp>
#include <gdem/io/lammps_dump.hpp>
#include <gdem/run/observer.hpp>
#include <gdem/run/summary.hpp>
#include <gdem/run/thermo.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <numbers>
#include <random>
#include <string>

namespace {
template <class Law>
void run(const char* label, const Law& law, std::uint64_t steps, const std::string& output) {
  auto [p, cell] = gdem::random_packing<double>({.particles = 500, .volume_fraction = 0.1});
  std::mt19937_64 g(7);
  std::normal_distribution<double> gauss(0.0, 0.02);
  for (auto& v : p.v)
    v = gdem::vec3<double>(gauss(g), gauss(g), gauss(g));
  gdem::simulation sim(p, cell, law, gdem::fixed_cell<double>{}, gdem::verlet_list<double>{0.2},
                       0.05);
  // The outputs: a production row (with the microstructure columns) every 20 steps, a frame
  // every quarter of the run. Unit diameter and density 6/pi, as random_packing's defaults.
  const double diameter = 1.0, density = 6.0 / std::numbers::pi;
  const std::filesystem::path dir(output);
  gdem::run::thermo_writer thermo;
  gdem::io::dump_writer dump;
  auto row = [&](const auto& s) {
    gdem::run::thermo_sample x = gdem::run::observe_thermo(s, diameter, density);
    gdem::run::observe_microstructure(s, x);
    x.step = s.step_count();
    x.phase = 1;
    thermo.write(x);
  };
  auto frame = [&](const auto& s) { dump.write(s, s.step_count()); };
  if (!output.empty()) {
    std::filesystem::create_directories(dir);
    thermo.create((dir / "thermo.csv").string());
    dump.open((dir / "dump.lammpstrj").string());
    row(sim);
    frame(sim);
  }
  std::printf("%s\n  %8s %14s %12s\n", label, "step", "pairs/particle", "KE/particle");
  for (int q = 0; q <= 4; ++q) {
    if (q > 0 && output.empty())
      sim.run(steps / 4);
    else if (q > 0)
      gdem::run::advance(sim, steps / 4, gdem::run::every(20, row),
                         gdem::run::every(std::max<std::uint64_t>(steps / 4, 1), frame));
    const double n = double(sim.state().size());
    std::printf("  %8llu %14.3f %12.3e\n", static_cast<unsigned long long>(sim.step_count()),
                2.0 * double(sim.contact_count()) / n, sim.translational_energy() / n);
  }
  if (output.empty())
    return;
  thermo.close();
  gdem::run::summary_options so;
  so.diameter = diameter;
  so.density = density;
  so.watch = gdem::fixed_volume_signals; // a fixed cell: the stress is what relaxes
  gdem::io::json parameters = gdem::io::json::make_object();
  parameters["contact.law"] = "cohesive_spring";
  parameters["ensemble.type"] = "fixed_cell";
  parameters["run.steps"] = steps;
  gdem::io::write_atomically(
      (dir / "summary.json").string(),
      gdem::run::summarise_thermo((dir / "thermo.csv").string(), parameters, so).dump());
  std::printf("  thermo.csv, dump.lammpstrj and summary.json in %s\n", output.c_str());
}
} // namespace

int main(int argc, char** argv) try {
  const std::uint64_t steps = argc > 1 ? std::stoull(argv[1]) : 4000;
  const std::string output = argc > 2 ? argv[2] : "";
  cohesive_spring<double> sticky;
  run("cohesive (f_c = 1e-3 kn a, d_c = 0.05 a):", sticky, steps, output);
  cohesive_spring<double> plain = sticky;
  plain.f_c = 0.0;
  run("without cohesion (f_c = 0):", plain, steps, "");
  return EXIT_SUCCESS;
} catch (const std::exception& e) {
  std::fprintf(stderr, "custom_contact_law: %s\n", e.what());
  return EXIT_FAILURE;
}
