// Example 01 — head-on collision of two mean-size spheres with the paper's contact parameters.
//
// Two spheres of diameter a = 1 (mass 1 in reduced units, rho = 6/pi) approach along x in a large
// fixed periodic cell. The paper's Hooke law (kn = kt = 1, gamma_n tc = 0.5, gamma_t = gamma_n/2,
// mu_s = 0.3, dt = 0.02 tc; docs/theory.md §1) predicts tc = 2.228464 and e_n = exp(-1/4).
//
//   two_spheres [dt_over_tc]      (default 0.02)
#include <gdem/gdem.hpp>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

int main(int argc, char** argv) try {
  using namespace gdem;
  const double dt_over_tc = argc > 1 ? std::stod(argv[1]) : 0.02;
  const auto cal = calibrate_hooke<double>(0.3, 1.0, 1.0, 0.5, 1.0, 0.5, dt_over_tc);

  particles<double> p;
  const triclinic_cell<double> cell(10.0, 10.0, 10.0);
  const double v0 =
      0.01; // approach speed (any value: the linear law's tc and e_n do not depend on it)
  const double density = 6.0 / std::numbers::pi;
  p.add(cell.to_reduced({5.0 - 0.55, 5.0, 5.0}), 1.0, density, {+0.5 * v0, 0, 0});
  p.add(cell.to_reduced({5.0 + 0.55, 5.0, 5.0}), 1.0, density, {-0.5 * v0, 0, 0});

  simulation sim(p, cell, hooke<double>(to_hooke_params(cal)), fixed_cell<double>{},
                 verlet_list<double>{0.2}, cal.dt);
  const auto res = measure_collision(sim);
  if (!res.completed) {
    std::fprintf(stderr, "collision did not complete\n");
    return 1;
  }
  std::printf("dt = %.6g (= %.4g tc)\n", cal.dt, dt_over_tc);
  std::printf("contact_time = %.6f\n", res.contact_time);
  std::printf("restitution = %.6f\n", res.restitution);
  std::printf("analytic contact_time = %.6f\n", cal.tc);
  std::printf("analytic restitution = %.6f\n", cal.e_n);
  std::printf("relative error: contact_time %.3e, restitution %.3e\n",
              res.contact_time / cal.tc - 1.0, res.restitution / cal.e_n - 1.0);
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "two_spheres: %s\n", e.what());
  return 2;
}
