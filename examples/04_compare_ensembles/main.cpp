// Example 04 — one state point under three ensembles.
//
// 1. constant_stress (the paper): p_ext and tau_ext/p_ext = 0.5 applied from the dilute start;
//    the flow chooses its volume fraction phi and shear rate gamma_dot = |D|.
// 2. constant_volume: the end state of run 1 (particles, cell and tangential springs) sheared at
//    the imposed dv_x/dy = 2 gamma_dot (|D| = gamma_dot) at its volume.
// 3. pressure_shear_rate: the same start, p_ext applied and dv_x/dy = 2 gamma_dot imposed.
// In steady viscometric flow the rheology does not depend on the ensemble: the three rows of the
// table should agree within their errors in phi, p, I and mu_1 (docs/theory.md §4, §5).
//
//   04_compare_ensembles [particles] [steps]     (defaults 1000, 200000 steps per ensemble)
#include <gdem/gdem.hpp>
#include <gdem/presets/srivastava2020.hpp>

#include <unsupported/Eigen/MatrixFunctions>

#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

namespace {
struct estimate {
  double mean = 0, error = 0;
};

/// Mean and standard error of independent block values.
estimate spread(const std::vector<double>& x) {
  double m = 0, v = 0;
  for (const double y : x)
    m += y / double(x.size());
  for (const double y : x)
    v += (y - m) * (y - m) / double(x.size() - 1);
  return {m, std::sqrt(v / double(x.size()))};
}

struct state_point {
  estimate phi, p, inertial, mu1, gamma_dot;
};

/// Run `steps` steps sampling every 100; from the steady part (gdem::steady_state_start on phi
/// and F_xy, else the second half) the means of 8 sub-blocks: phi, p, and I, mu_1, gamma_dot from
/// each block's mean stress and its L = log(F_end F_start^-1) / (t_end - t_start).
template <class Sim>
state_point run_and_measure(Sim& sim, std::uint64_t steps) {
  struct sample {
    double t, phi;
    gdem::mat3<double> sigma, f;
  };
  sim.reset_deformation_reference();
  std::vector<sample> s;
  std::vector<double> t, phi, fxy;
  for (std::uint64_t k = 0; k < steps; k += 100) {
    sim.run(100);
    s.push_back(
        {sim.time(), sim.solid_volume_fraction(), sim.stress(), sim.cell().deformation_gradient()});
    t.push_back(s.back().t);
    phi.push_back(s.back().phi);
    fxy.push_back(s.back().f(0, 1));
  }
  const auto start = gdem::steady_state_start(phi, t, fxy);
  const std::size_t k0 = start ? *start : s.size() / 2, blocks = 8;
  const std::size_t len = (s.size() - k0) / blocks;
  if (len < 2)
    throw std::runtime_error("too few samples for a steady estimate: run more steps");
  std::vector<double> b_phi, b_p, b_i, b_mu, b_gd;
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::size_t first = k0 + b * len, last = first + len - 1;
    gdem::mat3<double> sigma = gdem::mat3<double>::Zero();
    double ph = 0;
    for (std::size_t k = first; k <= last; ++k) {
      sigma += s[k].sigma / double(len);
      ph += s[k].phi / double(len);
    }
    const gdem::mat3<double> l =
        (s[last].f * s[first].f.inverse()).log() / (s[last].t - s[first].t);
    const auto r = gdem::compute_rheology(sigma, l);
    b_phi.push_back(ph);
    b_p.push_back(r.pressure);
    b_i.push_back(r.inertial_number);
    b_mu.push_back(r.mu1);
    b_gd.push_back(r.shear_rate);
  }
  return {spread(b_phi), spread(b_p), spread(b_i), spread(b_mu), spread(b_gd)};
}

void print_row(const char* name, const state_point& r) {
  std::printf("%-20s %8.4f +- %6.4f %8.3f +- %6.3f %8.4f +- %6.4f %8.4f +- %6.4f\n", name,
              r.phi.mean, r.phi.error, r.p.mean * 1e4, r.p.error * 1e4, r.inertial.mean,
              r.inertial.error, r.mu1.mean, r.mu1.error);
}
} // namespace

int main(int argc, char** argv) try {
  namespace paper = gdem::presets::srivastava2020;
  paper::parameters<double> par;
  par.particles = argc > 1 ? std::stoul(argv[1]) : 1000;
  const std::uint64_t steps = argc > 2 ? std::stoull(argv[2]) : 200000;

  auto stress = paper::make_simulation(par);
  const state_point cs = run_and_measure(stress, steps);
  const double rate = 2 * cs.gamma_dot.mean; // dv_x/dy with |D| = gamma_dot

  // Runs 2 and 3 start from run 1's end state, with its springs.
  const auto springs = stress.contact_histories();
  const auto law = stress.law();
  const auto opts = stress.options();
  gdem::simulation volume(stress.state(), stress.cell(), law, gdem::constant_volume<double>(rate),
                          paper::neighbour<double>(par.skin, par.inner_skin), opts);
  volume.set_contact_histories(springs);
  const state_point cv = run_and_measure(volume, steps);

  auto control = paper::applied_stress(par);
  control.shear_stress = 0;
  control.shear_rate = rate;
  gdem::simulation mixed(stress.state(), stress.cell(), law,
                         gdem::pressure_shear_rate<double>(control),
                         paper::neighbour<double>(par.skin, par.inner_skin), opts);
  mixed.set_contact_histories(springs);
  const state_point ps = run_and_measure(mixed, steps);

  std::printf("N = %zu, mu_s = %.2f, %llu steps per ensemble; constant_stress at tau/p = %.2f "
              "gives dv_x/dy = %.3e\n\n",
              par.particles, par.friction, static_cast<unsigned long long>(steps),
              par.shear_stress_ratio, rate);
  std::printf("%-20s %18s %18s %18s %18s\n", "ensemble", "phi", "p / 1e-4", "I", "mu_1");
  print_row("constant_stress", cs);
  print_row("constant_volume", cv);
  print_row("pressure_shear_rate", ps);
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "04_compare_ensembles: %s\n", e.what());
  return 2;
}
