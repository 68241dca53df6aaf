// Preparation protocols (gdem/run/protocol.hpp): a gas compressed under p_ext until the jammed
// test passes ends jammed (phi near random close packing, p at p_ext); the test refuses a window
// that is short, off in pressure or still moving; the compression plan lands on phi_target.
#include "support/support.hpp"

#include <gdem/gdem.hpp>
#include <gdem/run/protocol.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <deque>
#include <numbers>

namespace {

using T = double;
using gdem::run::thermo_sample;

thermo_sample at(double p, double phi, double e_kin) {
  thermo_sample s;
  s.p = p;
  s.phi = phi;
  s.e_kin = e_kin;
  return s;
}

} // namespace

TEST_CASE("the jammed test needs a full window at p_ext, phi steady and the particles still") {
  const gdem::run::jammed_test test{
      .window = 4, .p_ext = 2, .density = 1, .particles = 10, .mean_mass = 1};
  std::deque<thermo_sample> w{at(2, 0.6, 0), at(2.02, 0.6, 0), at(1.98, 0.6, 0)};
  CHECK_FALSE(test(w)); // three samples of four
  w.push_back(at(2, 0.6, 0));
  CHECK(test(w));
  w.push_front(at(100, 0.1, 1e3)); // only the last four samples count
  CHECK(test(w));
  auto off = w;
  off.back().p = 2.5; // mean p 2.125: 6% above p_ext
  CHECK_FALSE(test(off));
  auto drifting = w;
  drifting[3].phi = drifting[4].phi = 0.603; // 5e-3 between the halves
  CHECK_FALSE(test(drifting));
  auto moving = w;
  // v_rms = sqrt(2 E / (N m)) = 0.2 sqrt(p_ext / rho) with E = 0.4 for N = 10: above 0.1.
  for (std::size_t k = 1; k < moving.size(); ++k)
    moving[k].e_kin = 0.2 * 0.2 * 2 * 10 / 2;
  CHECK_FALSE(test(moving));
}

TEST_CASE("a gas compressed until the jammed test passes is jammed at p_ext") {
  const std::size_t n = 120;
  const double p_ext = 1e-4, density = 6.0 / std::numbers::pi;
  auto [state, cell] = gdem::random_packing<T>({.particles = n, .volume_fraction = 0.1, .seed = 5});
  const auto cal = gdem::calibrate_hooke<T>(0.3);
  const gdem::stress_control<T> applied{
      .pressure = p_ext, .shear_stress = 0, .cell_mass = gdem::default_cell_mass<T>(n)};
  gdem::simulation sim(std::move(state), std::move(cell),
                       gdem::hooke<T>(gdem::to_hooke_params(cal)),
                       gdem::constant_stress<T>(applied), gdem::verlet_list<T>(0.2), cal.dt);
  const std::uint64_t every = 100, max_steps = 100000;
  const gdem::run::jammed_test test{
      .window = 20, .p_ext = p_ext, .density = density, .particles = n, .mean_mass = 1};
  std::deque<thermo_sample> window;
  std::uint64_t calls = 0, samples = 0;
  const auto out = gdem::run::compress_until_jammed(
      sim, window, test, 0, max_steps, every,
      [&](const auto& s, std::uint64_t k) {
        CHECK(k % every == 0);
        return gdem::run::observe_thermo(s, 1.0, density);
      },
      [&](const auto& s, std::uint64_t k, const thermo_sample* x, bool) {
        ++calls;
        samples += x ? 1 : 0;
        CHECK(s.step_count() == k);
      });
  REQUIRE(out.jammed);
  CHECK(out.steps < max_steps);
  CHECK(out.steps % every == 0);
  CHECK(calls == out.steps);
  CHECK(samples == out.steps / every);
  CHECK(window.size() == test.window);
  double p = 0;
  for (const auto& s : window)
    p += s.p;
  p /= double(window.size());
  CHECK(std::abs(p / p_ext - 1) < 0.05);
  CHECK(std::abs(sim.pressure() / p_ext - 1) < 0.1);
  const double phi = sim.solid_volume_fraction();
  CHECK(phi > 0.55);
  CHECK(phi < 0.66);
  CHECK(2.0 * double(sim.force_bearing_count()) / double(n) > 3); // a contact network
}

TEST_CASE("the compression plan lands on the target volume fraction") {
  const double phi0 = 0.1, target = 0.62, rate = 1e-3, dt = 0.01;
  const std::uint64_t steps = gdem::run::compression_steps(phi0, target, rate, dt);
  CHECK(steps == std::uint64_t(std::ceil(std::log(target / phi0) / (3 * rate * dt))));
  const double r = gdem::run::compression_rate(phi0, target, steps, 0, dt);
  CHECK(r <= rate);
  CHECK(phi0 * std::exp(3 * r * double(steps) * dt) == doctest::Approx(target).epsilon(1e-12));
  // Resumed after 100 steps from the phi reached then: the same end.
  const double phi100 = phi0 * std::exp(3 * r * 100 * dt);
  const double r2 = gdem::run::compression_rate(phi100, target, steps, 100, dt);
  CHECK(r2 == doctest::Approx(r).epsilon(1e-12));
  CHECK(gdem::run::compression_rate(phi0, target, steps, steps, dt) == 0);
}
