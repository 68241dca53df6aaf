// Example 00 — the README's study: the paper's sheared flow at one state point, in one screen.
//
//   00_readme [particles] [steps]     (defaults 500, 200000)
#include <gdem/gdem.hpp>

#include <cstdio>
#include <string>

int main(int argc, char** argv) {
  using namespace gdem;
  const std::size_t n = argc > 1 ? std::stoul(argv[1]) : 500;
  const std::uint64_t steps = argc > 2 ? std::stoull(argv[2]) : 200000;

  auto [state, cell] = random_packing<double>({.particles = n, .volume_fraction = 0.05});
  const auto cal = calibrate_hooke<double>(/*mu_s=*/0.3); // tc, dt, gamma_n: docs/theory.md §1
  const stress_control<double> applied{
      .pressure = 1e-4, .shear_stress = 0.5e-4, .cell_mass = default_cell_mass<double>(n)};
  simulation sim(state, cell, hooke<double>(to_hooke_params(cal)), constant_stress<double>(applied),
                 nested_verlet_list<double>{0.2, 0.02}, cal.dt);
  sim.run(steps / 2); // the flow settles

  sim.reset_deformation_reference();         // F = I from here
  mat3<double> sigma = mat3<double>::Zero(); // stress averaged over the second half
  const double t0 = sim.time();
  for (int k = 0; k < 100; ++k) {
    sim.run(steps / 200);
    sigma += sim.stress() / 100.0;
  }
  mat3<double> l = mat3<double>::Zero(); // mean dv_x/dy = F_xy / Delta t
  l(0, 1) = sim.cell().deformation_gradient()(0, 1) / (sim.time() - t0);
  const auto r = compute_rheology(sigma, l);
  std::printf("phi = %.3f  p = %.3g  I = %.3f  mu_1 = %.3f  Z = %.2f\n",
              sim.solid_volume_fraction(), r.pressure, r.inertial_number, r.mu1,
              2.0 * double(sim.force_bearing_count()) / double(n));
}
