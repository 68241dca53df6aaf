// Conservation laws of the step (docs/theory.md §2, §4): energy and momentum in NVE, angular
// momentum of an isolated pair, the extended energy of constant_stress.
#include "support/collision.hpp"
#include "support/type_lists.hpp"

#include <gdem/contact/frictionless.hpp>
#include <gdem/contact/hertz_mindlin.hpp>
#include <gdem/contact/hooke.hpp>
#include <gdem/ensemble/constant_stress.hpp>
#include <gdem/neighbour/verlet_list.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <set>

using namespace gdem_test;

namespace {
using T = double;

/// Touching pairs (overlap > 0) by id.
template <class Sim>
std::set<id_pair> touching_pairs(const Sim& sim) {
  std::set<id_pair> out;
  const auto& p = sim.state();
  for (const auto& [i, j] : sim.pairs())
    if (sim.cell().min_image(p.s[i], p.s[j]).norm() < p.radius[i] + p.radius[j])
      out.insert(std::minmax(p.id[i], p.id[j]));
  return out;
}

double momentum_scale(const gdem::particles<double>& p) {
  double s = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    s += p.mass[i] * p.v[i].norm();
  return s;
}

gdem::frictionless<T> elastic() {
  return gdem::frictionless<T>({1.0, 0.0});
}

/// Max |E_ext(t) - E_ext(0) - W_shear(t)| over a run of total time t_end, relative to E_kin(0).
template <class Ens>
T energy_error(Ens ens, T dt, T t_end, std::uint64_t seed) {
  auto [p, c] = gas(120, 0.3, 0.03, seed);
  gdem::simulation sim(p, c, elastic(), ens, gdem::verlet_list<T>(0.3), dt);
  const T e0 = sim.extended_energy();
  const T scale = sim.translational_energy();
  T err = 0;
  std::size_t contacts = 0; // the most at any step: the gas collides
  const auto n = static_cast<std::uint64_t>(std::llround(t_end / dt));
  for (std::uint64_t k = 0; k < n; ++k) {
    sim.step();
    const T e = sim.extended_energy() - sim.ensemble().shear_work();
    err = std::max(err, std::abs(e - e0));
    contacts = std::max(contacts, sim.contact_count());
  }
  CHECK(contacts > 0);
  return err / scale;
}
} // namespace

TEST_CASE_TEMPLATE_DEFINE(
    "elastic dense packing in NVE: energy drift < 1e-4 over 1e4 steps, momentum "
    "conserved to round-off",
    Law, nve_conservation) {
  // No damping, no friction, dt = 0.02 tc (docs/theory.md §1). Random velocities (and spins)
  // of scale 0.005 sqrt(kn a^2/m) on the jammed packing (Hooke: initial kinetic energy 1/8 of
  // the total); contacts still open and close. Drift: the change of the energy averaged over the
  // first and the last tenth of the run, relative to E0 (the bounded O(dt^2) oscillation of
  // velocity Verlet averages out; its amplitude is checked separately).
  auto p = jammed_packing().first;
  const auto& cell = jammed_packing().second;
  std::mt19937_64 g(123);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.v[i] = 0.005 * vec3(gauss(g), gauss(g), gauss(g));
    p.w[i] = 0.01 * vec3(gauss(g), gauss(g), gauss(g));
  }
  const double dt = gdem::calibrate_hooke<double>(0.0).dt;
  gdem::simulation sim(p, cell, elastic_law<Law>(), gdem::fixed_cell<double>{},
                       gdem::verlet_list<double>(0.3), dt);
  const double e0 = sim.energy(), k0 = sim.translational_energy() + sim.rotational_energy();
  const double kt0 = sim.translational_energy();
  const auto contacts0 = touching_pairs(sim);
  const vec3 p0 = sim.momentum();
  const double pscale = momentum_scale(sim.state());
  // The paper's law runs the 1e4 steps; Hertz–Mindlin, an extra check, runs 2500 (to keep
  // the sanitizer build fast) against the same bound.
  const int steps = std::same_as<Law, gdem::hooke<double>> ? 10000 : 2500;
  const int window = steps / 10, sample = 5; // energy every 5 steps
  double max_dev = 0, e_first = 0, e_last = 0, kt_last = 0, dp = 0;
  for (int k = 1; k <= steps; ++k) {
    sim.step();
    if (k % sample != 0)
      continue;
    const double e = sim.energy();
    max_dev = std::max(max_dev, std::abs(e / e0 - 1.0));
    if (k <= window)
      e_first += e * sample / window;
    if (k > steps - window) {
      e_last += e * sample / window;
      kt_last += sim.translational_energy() * sample / window;
    }
    dp = std::max(dp, (sim.momentum() - p0).norm());
  }
  const double drift = std::abs(e_last - e_first) / e0;
  const auto contacts1 = touching_pairs(sim);
  std::size_t changed = 0;
  for (const auto& c : contacts0)
    changed += contacts1.count(c) ? 0 : 1;
  for (const auto& c : contacts1)
    changed += contacts0.count(c) ? 0 : 1;
  INFO(std::string(Law::name), ": E0 = ", e0, " (kinetic ", k0, "), drift ", drift, ", end-to-end ",
       std::abs(sim.energy() / e0 - 1.0), ", max deviation ", max_dev, ", |dP| ", dp,
       " of sum m|v| ", pscale, ", contacts ", sim.contact_count(), " (", changed,
       " opened or closed), <K_trans> at the end / K_trans(0) = ", kt_last / kt0);
  CHECK(sim.contact_count() > 2 * sim.state().size()); // dense: coordination > 4
  CHECK(drift < 1e-4);
  CHECK(max_dev < 1e-3); // bounded fluctuation
  CHECK(dp < 1e-13 * pscale);
  // Not frozen: energy is exchanged between kinetic and elastic (equipartition would halve the
  // kinetic energy of a harmonic solid) and the contact network changes.
  CHECK(std::abs(kt_last / kt0 - 1.0) > 0.2);
  CHECK(changed > 10);
}
TEST_CASE_TEMPLATE_APPLY(nve_conservation, gdem_test::all_laws);

TEST_CASE_TEMPLATE_DEFINE("isolated pair: total angular momentum is conserved to round-off", Law,
                          pair_angular_momentum_conserved) {
  // With the proportional lever arms l_i + l_j = |r_ij| the spin torques cancel the orbital
  // torque r_ij x f_t exactly, kick by kick (docs/theory.md §2).
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 10; ++trial) {
    const double d1 = 1.0 + 0.1 * u(gen), d2 = 1.0 + 0.1 * u(gen);
    const vec3 n = vec3(u(gen), u(gen), u(gen)).normalized();
    const vec3 vrel = -0.05 * n + 0.04 * vec3(u(gen), u(gen), u(gen));
    const vec3 w1 = 0.1 * vec3(u(gen), u(gen), u(gen)), w2 = 0.1 * vec3(u(gen), u(gen), u(gen));
    auto sim = two_spheres(friction_law<Law>(trial % 2 ? 0.3 : 1.0, 0.5), 0.02,
                           (0.5 * (d1 + d2) + 0.01) * n, vrel, d1, d2, w1, w2);
    const vec3 l0 = pair_angular_momentum(sim);
    const vec3 p0 = sim.momentum();
    const auto& p = sim.state();
    const double scale = sim.state().mass[0] * vrel.norm() * d1 + p.inertia[0] * w1.norm() +
                         p.inertia[1] * w2.norm();
    double worst = 0;
    int contact_steps = 0;
    for (int k = 0; k < 600; ++k) {
      sim.step();
      contact_steps += sim.contact_count() > 0 ? 1 : 0;
      worst = std::max(worst, (pair_angular_momentum(sim) - l0).norm() / scale);
      CHECK((sim.momentum() - p0).norm() < 1e-15 * scale);
    }
    INFO("max |dL| / L = ", worst, " over ", contact_steps, " contact steps");
    CHECK(contact_steps > 10);
    // Round-off accumulates over the steps (positions are stored as reduced coordinates of a cell
    // 20 wide); measured <= 2.4e-13, against ~1e-4 with the l = R lever arms (next test).
    CHECK(worst < 1e-12);
    // The spins really changed: the test is not vacuous.
    CHECK((p.w[0] - w1).norm() > 1e-3 * w1.norm());
  }
}
TEST_CASE_TEMPLATE_APPLY(pair_angular_momentum_conserved, gdem_test::frictional_laws);

TEST_CASE("constant_stress conserves the extended energy to O(dt^2) (tau = 0 and tau != 0)") {
  // p_ext of the order of the gas's kinetic pressure: the cell moves appreciably.
  for (const T tau : {0.0, 2e-5}) {
    CAPTURE(tau);
    gdem::stress_control<T> sc{1e-4, tau, 0.0, 0.0};
    gdem::constant_stress<T> ens(sc);
    ens.for_particles(120);
    const T dt = 0.04, t_end = 120.0;
    // Summed over six gases: the maximum error of one chaotic trajectory depends on its few
    // closest collisions, and its dt / (dt/2) ratio spreads 2.6-8 with the compiler's rounding.
    T e1 = 0, e2 = 0;
    for (const std::uint64_t seed : {3, 4, 5, 6, 7, 8}) {
      e1 += energy_error(ens, dt, t_end, seed);
      e2 += energy_error(ens, dt / 2, t_end, seed);
    }
    MESSAGE("relative extended-energy error: dt " << e1 << ", dt/2 " << e2 << ", ratio "
                                                  << e1 / e2);
    CHECK(e1 < 6e-2);
    CHECK(e1 / e2 > 2.8);
    CHECK(e1 / e2 < 5.5);
  }
}
