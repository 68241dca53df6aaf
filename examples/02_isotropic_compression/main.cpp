// Example 02 — jam a dilute gas under an isotropic pressure.
//
// N frictional spheres start as a random gas at phi = 0.05 in a cell driven by constant_stress
// with p_ext a/kn = 1e-4 and tau_ext = 0: the cell shrinks until the contact network carries p_ext
// and the particles stop. gdem::run::compress_until_jammed (gdem/run/protocol.hpp) steps it and
// samples it every 200 steps; every 4000 steps the program prints the volume fraction phi, p/p_ext,
// the coordination number Z = 2 Nc/N (force-bearing contacts) and the rms velocity in
// sqrt(p/rho); it stops when the packing is jammed (criterion below) or after max_steps.
//
//   02_isotropic_compression [particles] [max_steps]     (defaults 1000, 200000)
#include <gdem/gdem.hpp>
#include <gdem/run/protocol.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <numbers>
#include <string>

int main(int argc, char** argv) try {
  using namespace gdem;
  const std::size_t n = argc > 1 ? std::stoul(argv[1]) : 1000;
  const std::uint64_t max_steps = argc > 2 ? std::stoull(argv[2]) : 200000;
  const double p_ext = 1e-4, density = 6.0 / std::numbers::pi;

  auto [state, cell] = random_packing<double>({.particles = n, .volume_fraction = 0.05});
  const auto cal = calibrate_hooke<double>(/*mu_s=*/0.3); // docs/theory.md §1
  const stress_control<double> applied{
      .pressure = p_ext, .shear_stress = 0, .cell_mass = default_cell_mass<double>(n)};
  simulation sim(std::move(state), std::move(cell), hooke<double>(to_hooke_params(cal)),
                 constant_stress<double>(applied), nested_verlet_list<double>(0.2, 0.02), cal.dt);

  // Jammed (gdem::run::jammed_test, as gdem-run's preparation): over the last 20 samples of
  // 200 steps, mean p within 5% of p_ext, phi drifting by less than 2e-3 between the window's
  // halves, rms velocity below 0.1 sqrt(p/rho).
  const std::uint64_t sample = 200;
  const run::jammed_test test{
      .window = 20, .p_ext = p_ext, .density = density, .particles = n, .mean_mass = 1};
  const double v_scale = std::sqrt(p_ext / density);
  std::printf("%8s %8s %8s %6s %10s\n", "step", "phi", "p/p_ext", "Z", "v_rms");
  std::deque<run::thermo_sample> window;
  const run::preparation_outcome out = run::compress_until_jammed(
      sim, window, test, 0, max_steps, sample,
      [&](const auto& s, std::uint64_t) { return run::observe_thermo(s, 1.0, density); },
      [&](const auto&, std::uint64_t k, const run::thermo_sample* x, bool jammed) {
        if (x && (k % (20 * sample) == 0 || jammed))
          std::printf("%8llu %8.4f %8.3f %6.3f %10.4f\n", static_cast<unsigned long long>(k),
                      x->phi, x->p / p_ext, x->z, std::sqrt(2 * x->e_kin / double(n)) / v_scale);
      });
  if (!out.jammed) {
    std::printf("not jammed after %llu steps\n", static_cast<unsigned long long>(max_steps));
    return 1;
  }
  // Z2 counts the contacts between non-rattlers only (particles with at least two
  // force-bearing contacts; docs/theory.md §5).
  std::vector<decltype(sim)::contact_sample> raw;
  sim.sample_contacts(raw);
  std::vector<contact_record<double>> rec;
  for (const auto& c : raw)
    rec.push_back({c.i, c.j, c.normal, c.normal_force});
  const auto counts = count_contacts(rec, n);
  std::printf("jammed at step %llu: phi = %.4f, Z = %.3f, Z2 = %.3f (%zu rattlers of %zu)\n",
              static_cast<unsigned long long>(sim.step_count()), sim.solid_volume_fraction(),
              2.0 * double(sim.force_bearing_count()) / double(n), counts.coordination_nonrattler,
              counts.n_rattlers, n);
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "02_isotropic_compression: %s\n", e.what());
  return 2;
}
