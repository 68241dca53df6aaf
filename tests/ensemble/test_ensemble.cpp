// Ensembles (docs/theory.md §4): stress balance, compression to jamming, imposed rates,
// Lees–Edwards contacts, flips under shear, the internal stress; the contract of every ensemble.
#include "support/support.hpp"
#include "support/type_lists.hpp"

#include <gdem/gdem.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <string>

namespace {

using T = double;
using mat3 = gdem::mat3<double>;
using vec3 = gdem::vec3<double>;
using gdem_test::gas;

gdem::frictionless<T> elastic() {
  return gdem::frictionless<T>({1.0, 0.0});
}

} // namespace

TEST_CASE("constant_stress: isotropic dilation only, shear stress balance <sigma_xy> = -tau") {
  // Compress a small frictional system at p_ext, then apply tau: the cell momentum equation makes
  // the time average of V (sigma - sigma_ext) equal to Delta P_g / t, so the averages converge.
  const auto cal = gdem::calibrate_hooke<T>(0.3);
  auto [p, c] = gdem::random_packing<T>({.particles = 200, .volume_fraction = 0.05, .seed = 5});
  const T p_ext = 1e-4, tau = 0.5 * p_ext;
  gdem::stress_control<T> sc{p_ext, 0.0, 0.0, 0.0};
  gdem::simulation sim(p, c, gdem::hooke<T>(gdem::to_hooke_params(cal)),
                       gdem::constant_stress<T>(sc), gdem::verlet_list<T>(0.2), cal.dt);
  sim.run(25000);
  // Jammed at p_ext: mean pressure over a window within 2%.
  T pm = 0;
  const int nw = 2000;
  for (int k = 0; k < nw; ++k) {
    sim.step();
    pm += sim.pressure();
  }
  pm /= nw;
  MESSAGE("compressed: phi = " << sim.solid_volume_fraction() << ", <p>/p_ext = " << pm / p_ext);
  CHECK(pm / p_ext == doctest::Approx(1.0).epsilon(0.02));
  CHECK(sim.solid_volume_fraction() > 0.55);
  CHECK(sim.contact_count() > 200);
  // tau = 0: once jammed, no shear flow develops.
  const T fxy0 = sim.cell().deformation_gradient()(0, 1);
  sim.run(10000);
  CHECK(std::abs(sim.cell().deformation_gradient()(0, 1) - fxy0) < 2e-3);

  sim.ensemble().set_applied(p_ext, tau);
  sim.reset_deformation_reference();
  mat3 mean = mat3::Zero();
  const int ns = 20000;
  for (int k = 0; k < ns; ++k) {
    sim.step();
    mean += sim.stress();
  }
  mean /= ns;
  const mat3 f = sim.cell().deformation_gradient();
  MESSAGE("sheared: <sigma_xy>/tau = " << mean(0, 1) / tau << ", <p>/p_ext = "
                                       << mean.trace() / 3 / p_ext << ", F_xy = " << f(0, 1));
  // |Delta P_g| / (t V) bounds the deviation; a 10% band on tau is several error bars here.
  CHECK(mean(0, 1) / -tau == doctest::Approx(1.0).epsilon(0.1));
  CHECK(std::abs(mean(0, 2)) < 0.1 * tau);
  CHECK(std::abs(mean(1, 2)) < 0.1 * tau);
  CHECK(mean.trace() / 3 / p_ext == doctest::Approx(1.0).epsilon(0.05));
  CHECK(f(0, 1) > 0.05); // tau > 0 drives dv_x/dy > 0
  CHECK(f(0, 0) == doctest::Approx(f(1, 1)).epsilon(1e-12));
  CHECK(f(1, 1) == doctest::Approx(f(2, 2)).epsilon(1e-12));
}

TEST_CASE("constant_volume: volume constant to round-off, L as prescribed, SLLOD flow") {
  auto [p, c] = gas(150, 0.3, 0.01, 9);
  const T rate = 0.02;
  gdem::simulation sim(p, c, elastic(), gdem::constant_volume<T>(rate), gdem::verlet_list<T>(0.3),
                       0.04);
  const T v0 = sim.cell().volume();
  sim.run(3000); // strain 2.4: several flips
  CHECK(sim.flip_count() >= 2);
  CHECK(std::abs(sim.cell().volume() / v0 - 1) < 1e-12);
  const mat3 l = sim.ensemble().velocity_gradient();
  CHECK(l(0, 1) == rate);
  CHECK(l.norm() == doctest::Approx(rate));
  // F follows exp(L t) exactly: F_xy = rate * t.
  const mat3 f = sim.cell().deformation_gradient();
  CHECK(f(0, 1) == doctest::Approx(rate * sim.time()).epsilon(1e-10));
  CHECK(f(0, 0) == doctest::Approx(1.0).epsilon(1e-12));
  CHECK_THROWS_AS(static_cast<void>(gdem::constant_volume<T>(mat3::Identity())),
                  gdem::parameter_error);
}

TEST_CASE("a contact across the periodic boundary sees the Lees–Edwards velocity") {
  // The same pair geometry, once inside the cell and once straddling the y boundary: with zero
  // peculiar velocities both see v_ij = L r_ij and must feel identical forces.
  const auto cal = gdem::calibrate_hooke<T>(0.3);
  const T side = 8.0, rate = 0.05;
  const gdem::triclinic_cell<T> cell(side, side, side);
  const vec3 r12(0.3, 0.9, 0.1); // |r| < 1: overlapping unit spheres
  auto forces = [&](const vec3& centre) {
    gdem::particles<T> p;
    p.add(cell.to_reduced(centre + 0.5 * r12), 1.0, 6 / std::numbers::pi);
    p.add(cell.to_reduced(centre - 0.5 * r12), 1.0, 6 / std::numbers::pi);
    for (auto& s : p.s)
      s = gdem::triclinic_cell<T>::wrap(s);
    gdem::simulation sim(p, cell, gdem::hooke<T>(gdem::to_hooke_params(cal)),
                         gdem::constant_volume<T>(rate), gdem::all_pairs<T>{}, cal.dt);
    return sim.state().f[0];
  };
  const vec3 inside = forces(vec3(4, 4, 4));
  const vec3 across = forces(vec3(4, 0.1, 4)); // particle 2 wraps to y ~ 7.65
  CHECK((inside - across).norm() < 1e-14);
  // The affine term is really there: the tangential damping of v_ij = L r_ij.
  gdem::particles<T> p;
  p.add(cell.to_reduced(vec3(4, 4, 4) + 0.5 * r12), 1.0, 6 / std::numbers::pi);
  p.add(cell.to_reduced(vec3(4, 4, 4) - 0.5 * r12), 1.0, 6 / std::numbers::pi);
  gdem::simulation rest(p, cell, gdem::hooke<T>(gdem::to_hooke_params(cal)), gdem::fixed_cell<T>{},
                        gdem::all_pairs<T>{}, cal.dt);
  CHECK((inside - rest.state().f[0]).norm() > 1e-4 * rate);
}

TEST_CASE("steady shear with flips agrees with the same run without flips while it is valid") {
  const auto cal = gdem::calibrate_hooke<T>(0.3);
  auto state = gas(200, 0.3, 0.0, 13); // not a structured binding: the lambda captures its parts
  auto& p = std::get<0>(state);
  auto& c = std::get<1>(state);
  auto make = [&](bool flips) {
    gdem::step_options<T> o;
    o.dt = cal.dt;
    o.flips = flips;
    return gdem::simulation(p, c, gdem::hooke<T>(gdem::to_hooke_params(cal)),
                            gdem::constant_volume<T>(0.02), gdem::verlet_list<T>(0.2), o);
  };
  auto a = make(true), b = make(false);
  // Up to strain 0.9 the unflipped cell (side ~ 10.2) keeps widths > 2 (cutoff + skin).
  const auto n = static_cast<int>(0.9 / (0.02 * cal.dt));
  for (int k = 0; k < n; ++k) {
    a.step();
    b.step();
  }
  REQUIRE(a.flip_count() == 1);
  REQUIRE(b.flip_count() == 0);
  const T scale = b.stress().norm();
  CHECK(scale > 0);
  CHECK((a.stress() - b.stress()).norm() < 1e-8 * scale);
  for (std::size_t i = 0; i < p.size(); ++i) {
    // Same physical positions modulo the lattice.
    const vec3 d =
        b.cell().h_inv() * (a.cell().to_real(a.state().s[i]) - b.cell().to_real(b.state().s[i]));
    CHECK((d - d.array().round().matrix()).norm() < 1e-9);
    CHECK((a.state().v[i] - b.state().v[i]).norm() < 1e-9);
  }
  CHECK((a.cell().deformation_gradient() - b.cell().deformation_gradient()).norm() < 1e-12);
}

TEST_CASE("the contact virial equals the brute-force sum of r_ij (x) f_ij; stress is symmetric") {
  auto [p, c] = gas(150, 0.3, 0.02, 21);
  // Shrink the particles' cell to create many contacts: scale the cell at fixed s.
  mat3 h = c.h() * 0.72;
  h(0, 1) = 0.3 * h(0, 0);
  const gdem::triclinic_cell<T> cell(h);
  const T gn = 0.2;
  gdem::simulation sim(p, cell, gdem::frictionless<T>({1.0, gn}), gdem::fixed_cell<T>{},
                       gdem::linked_cells<T>{}, 0.04);
  const auto& s = sim.state();
  mat3 w = mat3::Zero();
  std::size_t contacts = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j) {
      const vec3 r = cell.min_image(s.s[i], s.s[j]);
      const T d = r.norm(), rs = s.radius[i] + s.radius[j];
      if (d >= rs)
        continue;
      ++contacts;
      const vec3 n = r / d;
      const T me = s.mass[i] * s.mass[j] / (s.mass[i] + s.mass[j]);
      const vec3 f = ((rs - d) - gn * me * (s.v[i] - s.v[j]).dot(n)) * n;
      w += r * f.transpose();
    }
  REQUIRE(contacts > 50);
  CHECK(contacts == sim.contact_count());
  CHECK((sim.contact_virial() - w).norm() < 1e-12 * w.norm());
  CHECK((sim.contact_virial() - sim.contact_virial().transpose()).norm() < 1e-12 * w.norm());
  mat3 k = mat3::Zero();
  for (std::size_t i = 0; i < s.size(); ++i)
    k += s.mass[i] * s.v[i] * s.v[i].transpose();
  CHECK((sim.stress() - gdem::sym<T>(w + k) / cell.volume()).norm() < 1e-12 * sim.stress().norm());
  CHECK((sim.stress() - sim.stress().transpose()).norm() == 0.0);
}

TEST_CASE("a collapsing cell stops with a diagnosis and leaves the last good state") {
  auto [p, c] = gas(100, 0.2, 0.0, 4);
  // Strong compression along z only: Lz shrinks until the width condition fails.
  mat3 l = mat3::Zero();
  l(2, 2) = -0.5;
  gdem::simulation sim(p, c, elastic(), gdem::imposed_rate<T>(l), gdem::verlet_list<T>(0.2), 0.04);
  bool thrown = false;
  for (int k = 0; k < 10000 && !thrown; ++k) {
    const auto s_before = sim.state().s;
    const mat3 h_before = sim.cell().h();
    const auto step_before = sim.step_count();
    try {
      sim.step();
    } catch (const gdem::simulation_error& e) {
      thrown = true;
      CHECK(std::string(e.what()).find("cell collapse") != std::string::npos);
      CHECK(sim.cell().h() == h_before);
      CHECK(sim.step_count() == step_before);
      for (std::size_t i = 0; i < s_before.size(); ++i)
        CHECK(sim.state().s[i] == s_before[i]);
    }
    CHECK(sim.cell().h().allFinite());
  }
  CHECK(thrown);
}

TEST_CASE("stress-controlled ensembles reject bad parameters by name") {
  CHECK_THROWS_WITH_AS(gdem::constant_stress<T>({-1e-4, 0, 0, 0}),
                       doctest::Contains("ensemble.pressure"), gdem::parameter_error);
  CHECK_THROWS_WITH_AS(gdem::constant_stress<T>({1e-4, 0, -1, 0}),
                       doctest::Contains("ensemble.cell_mass"), gdem::parameter_error);
  CHECK_THROWS_WITH_AS(gdem::pressure_shear_rate<T>({1e-4, 1e-5, 0, 0.01}),
                       doctest::Contains("ensemble.shear_stress_ratio"), gdem::parameter_error);
  CHECK(gdem::default_cell_mass<T>(1000) == doctest::Approx(1000 / 4.84));
}

TEST_CASE("a stress ensemble without a cell mass takes the default of its particles") {
  const auto [gas_state, gas_cell] =
      gdem::random_packing<T>({.particles = 40, .volume_fraction = 0.05});
  gdem::particles<T> p; // the same gas at twice the size: W_g = N m a^2 / 2.2^2
  for (std::size_t i = 0; i < gas_state.size(); ++i)
    p.add_with_mass(gas_state.s[i], 2.0 * 2.0 * gas_state.radius[i], 8.0);
  const gdem::triclinic_cell<T> cell(gas_cell.h() * 2.0);
  const gdem::hooke<T> law(gdem::to_hooke_params(gdem::calibrate_hooke<T>(0.3)));
  gdem::simulation sim(p, cell, law, gdem::constant_stress<T>({.pressure = 1e-4}),
                       gdem::all_pairs<T>{}, 0.01);
  CHECK(sim.ensemble().cell_mass() == doctest::Approx(gdem::default_cell_mass(p)));
  CHECK(sim.ensemble().cell_mass() > 10.0 * gdem::default_cell_mass<T>(40));
  gdem::constant_stress<T> given({.pressure = 1e-4, .cell_mass = 3.0});
  gdem::simulation sim2(p, cell, law, given, gdem::all_pairs<T>{}, 0.01);
  CHECK(sim2.ensemble().cell_mass() == 3.0);
}

namespace {
/// An ensemble that does not say whether it reads the stress.
struct silent_ensemble {
  using scalar_type = double;
  void half_kick(const gdem::ensemble_context<double>&) noexcept {}
  [[nodiscard]] mat3 velocity_gradient() const noexcept { return mat3::Zero(); }
  [[nodiscard]] bool mtk() const noexcept { return false; }
  [[nodiscard]] double cell_energy(const gdem::triclinic_cell<double>&) const noexcept {
    return 0.0;
  }
};
struct declared_ensemble : silent_ensemble {
  static constexpr bool uses_stress = false;
};
} // namespace

TEST_CASE("an ensemble must declare uses_stress; the barostats are stress_driven") {
  CHECK_FALSE(gdem::ensemble<silent_ensemble>);
  CHECK(gdem::ensemble<declared_ensemble>);
  CHECK_FALSE(gdem::stress_driven<declared_ensemble>);
  CHECK(gdem::stress_driven<gdem::constant_stress<double>>);
  CHECK(gdem::has_cell_momentum<gdem::pressure_shear_rate<double>>);
  CHECK_FALSE(gdem::stress_driven<gdem::constant_volume<double>>);
  CHECK_FALSE(gdem::has_cell_momentum<gdem::fixed_cell<double>>);
}

TEST_CASE_TEMPLATE_DEFINE("every ensemble: the run does not depend on the thread count, and the "
                          "peculiar momentum stays zero",
                          E, ensemble_contract) {
  // A sheared or compressed dense frictional packing with spatial sorting: one and two threads
  // give the same state bit for bit, and the total peculiar momentum, zero at the start, stays
  // zero to round-off under the ensemble's -L p and cell-momentum terms.
  auto packing = gdem_test::dense_packing({.n = 1300, .phi = 0.6, .seed = 9, .v = 0.02});
  auto& p = packing.first;
  const auto& c = packing.second;
  vec3 momentum = vec3::Zero();
  double mass = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    momentum += p.mass[i] * p.v[i];
    mass += p.mass[i];
  }
  for (auto& v : p.v)
    v -= momentum / mass;
  const auto cal = gdem::calibrate_hooke<T>(0.3);
  auto run = [&](unsigned threads) {
    gdem::step_options<T> o;
    o.dt = cal.dt;
    o.threads = threads;
    o.sort_every = 2;
    gdem::simulation sim(p, c, gdem::hooke<T>(gdem::to_hooke_params(cal)),
                         gdem_test::make_ensemble<E>(p.size()),
                         gdem_test::make_strategy<gdem::nested_verlet_list<T>>(), o);
    sim.run(60);
    return sim;
  };
  const auto one = run(1), two = run(2);
  double scale = 0;
  for (std::size_t i = 0; i < one.state().size(); ++i)
    scale += one.state().mass[i] * one.state().v[i].norm();
  INFO(std::string(E::name), ": |P| = ", one.momentum().norm(), " of sum m|v| = ", scale);
  CHECK(one.momentum().norm() < 1e-12 * scale);
  CHECK(one.cell().h() == two.cell().h());
  CHECK(one.stress() == two.stress());
  bool same = true;
  for (std::size_t i = 0; i < one.state().size(); ++i)
    same = same && one.state().id[i] == two.state().id[i] && one.state().s[i] == two.state().s[i] &&
           one.state().v[i] == two.state().v[i] && one.state().w[i] == two.state().w[i];
  CHECK(same);
}
TEST_CASE_TEMPLATE_APPLY(ensemble_contract, gdem_test::all_ensembles);
