// Example 03 — the paper's stress-controlled simple shear at one state point.
//
// gdem::presets::srivastava2020 names the paper's law, ensemble, neighbour strategy and
// parameters; make_simulation builds the system at its dilute start with p_ext and tau_ext on
// (the paper's protocol). The program runs it, finds where the flow becomes steady (drift test
// on phi and on the slope of F_xy, gdem/stats/steady_state.hpp) and prints the steady inertial
// number I, volume fraction phi and shear stress ratio mu_1 with standard errors: phi by
// blocking (gdem/stats/blocking.hpp); I and mu_1 from the stress and velocity gradient averaged
// over each of 8 sub-blocks of the steady window (gdem/measure/rheology.hpp), the error from
// their spread.
//
//   03_stress_controlled_flow [particles] [steps] [tau_over_p]   (defaults 1000, 300000, 0.5)
#include <gdem/measure/rheology.hpp>
#include <gdem/presets/srivastava2020.hpp>
#include <gdem/stats/blocking.hpp>
#include <gdem/stats/steady_state.hpp>

#include <unsupported/Eigen/MatrixFunctions>

#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

namespace {
struct sample {
  double t, phi;
  gdem::mat3<double> sigma, f; // stress, deformation gradient
};

struct estimate {
  double mean = 0, error = 0;
};

/// Mean and standard error of the block values.
estimate spread(const std::vector<double>& x) {
  double m = 0, v = 0;
  for (const double y : x)
    m += y / double(x.size());
  for (const double y : x)
    v += (y - m) * (y - m) / double(x.size() - 1);
  return {m, std::sqrt(v / double(x.size()))};
}
} // namespace

int main(int argc, char** argv) try {
  namespace paper = gdem::presets::srivastava2020;
  paper::parameters<double> par;
  par.particles = argc > 1 ? std::stoul(argv[1]) : 1000;
  const std::uint64_t steps = argc > 2 ? std::stoull(argv[2]) : 300000;
  par.shear_stress_ratio = argc > 3 ? std::stod(argv[3]) : 0.5;

  paper::simulation<double> sim = paper::make_simulation(par);
  std::printf("N = %zu, mu_s = %.2f, p a/kn = %.0e, tau/p = %.2f, dt = %.5f, %llu steps\n",
              par.particles, par.friction, par.pressure, par.shear_stress_ratio, sim.dt(),
              static_cast<unsigned long long>(steps));
  std::vector<sample> s;
  const std::uint64_t every = 100;
  for (std::uint64_t k = 0; k < steps; k += every) {
    sim.run(every);
    s.push_back(
        {sim.time(), sim.solid_volume_fraction(), sim.stress(), sim.cell().deformation_gradient()});
  }

  std::vector<double> t, phi, fxy;
  for (const auto& x : s) {
    t.push_back(x.t);
    phi.push_back(x.phi);
    fxy.push_back(x.f(0, 1));
  }
  const auto start = gdem::steady_state_start(phi, t, fxy);
  const std::size_t k0 = start ? *start : s.size() / 2;
  std::printf("steady from step %llu (%s), %zu samples\n",
              static_cast<unsigned long long>((k0 + 1) * every),
              start ? "drift test passed" : "no steady start found: second half used",
              s.size() - k0);

  if (s.size() - k0 < 16) {
    std::printf("too few samples for a steady estimate: run more steps\n");
    return 1;
  }
  const auto phi_b = gdem::block_average(std::vector<double>(phi.begin() + long(k0), phi.end()));
  std::vector<double> inertial, mu1;
  const std::size_t blocks = 8, len = (s.size() - k0) / blocks;
  for (std::size_t b = 0; b < blocks; ++b) {
    const sample &a = s[k0 + b * len], &z = s[k0 + (b + 1) * len - 1];
    gdem::mat3<double> sigma = gdem::mat3<double>::Zero();
    for (std::size_t k = k0 + b * len; k < k0 + (b + 1) * len; ++k)
      sigma += s[k].sigma / double(len);
    // L over the block from the continuous deformation gradient: log(F_z F_a^-1) / (t_z - t_a).
    const gdem::mat3<double> l = (z.f * a.f.inverse()).log() / (z.t - a.t);
    const auto r = gdem::compute_rheology(sigma, l);
    inertial.push_back(r.inertial_number);
    mu1.push_back(r.mu1);
  }
  const estimate i_e = spread(inertial), mu_e = spread(mu1);
  std::printf("I    = %.4f +- %.4f\n", i_e.mean, i_e.error);
  std::printf("phi  = %.4f +- %.4f%s\n", phi_b.mean, phi_b.std_error,
              phi_b.plateau_found ? "" : " (no blocking plateau: a lower bound)");
  std::printf("mu_1 = %.4f +- %.4f\n", mu_e.mean, mu_e.error);
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "03_stress_controlled_flow: %s\n", e.what());
  return 2;
}
