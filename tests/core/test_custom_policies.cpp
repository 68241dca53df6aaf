// Policies written outside the library (examples 06 and 07): a cohesive contact law that reaches
// beyond contact, and an ensemble that acts on the particle momenta.
#include "../../examples/06_custom_contact_law/cohesive_spring.hpp"
#include "../../examples/07_custom_ensemble/viscous_drag.hpp"
#include "support/support.hpp"

#include <gdem/contact/hooke.hpp>
#include <gdem/ensemble/fixed_cell.hpp>
#include <gdem/neighbour/nested_verlet_list.hpp>
#include <gdem/neighbour/verlet_list.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <vector>

using namespace gdem_test;

TEST_CASE_TEMPLATE("a cohesive pair apart but within the law's reach is attracted; beyond it not",
                   Neighbour, gdem::all_pairs<double>, gdem::verlet_list<double>,
                   gdem::nested_verlet_list<double>) {
  const cohesive_spring<double> law; // f_c = 1e-3, reach d_c = 0.05 beyond contact
  const double dt = 0.05;
  for (const double gap : {0.02, 0.049, 0.051, 0.08}) {
    CAPTURE(gap);
    auto sim = two_spheres(law, dt, vec3(1.0 + gap, 0.0, 0.0), vec3::Zero(), 1.0, 1.0, vec3::Zero(),
                           vec3::Zero(), Neighbour{});
    const bool within = gap < law.d_c;
    CHECK(sim.contact_cutoff() == doctest::Approx(1.0 + law.d_c));
    CHECK(sim.contact_count() == (within ? 1u : 0u));
    // Particle 0 sits at +x of particle 1: the pull-off force on it points to -x.
    const vec3 f0 = sim.state().f[0];
    if (within) {
      CHECK(f0[0] == doctest::Approx(-law.f_c).epsilon(1e-12));
      CHECK(f0.tail<2>().norm() == 0.0);
    } else {
      CHECK(f0.norm() == 0.0);
    }
    const double d0 = branch(sim).norm();
    sim.run(20);
    if (within)
      CHECK(branch(sim).norm() < d0 - 1e-4); // drawn together
    else
      CHECK(branch(sim).norm() == doctest::Approx(d0).epsilon(1e-14));
  }
}

TEST_CASE("the drag ensemble's kinetic energy decays as exp(-2 t / tau)") {
  // 27 spheres on a lattice of spacing 3 with random velocities of at most 0.01: in 200 steps of
  // 0.05 none moves by more than 0.2, so no pair meets and no force acts. The drag's half-step
  // factors are then the only change of v', and their product is exp(-2 t / tau) up to rounding
  // (about 400 multiplications: a relative error of ~1e-13, checked at 1e-11).
  const gdem::triclinic_cell<double> cell(9.0, 9.0, 9.0);
  gdem::particles<double> p;
  std::mt19937_64 g(3);
  std::uniform_real_distribution<double> u(-0.01, 0.01);
  for (int x = 0; x < 3; ++x)
    for (int y = 0; y < 3; ++y)
      for (int z = 0; z < 3; ++z)
        p.add(cell.to_reduced(vec3(3.0 * x + 1.5, 3.0 * y + 1.5, 3.0 * z + 1.5)), 1.0, density,
              vec3(u(g), u(g), u(g)));
  const double tau = 2.0, dt = 0.05;
  const auto cal = gdem::calibrate_hooke<double>();
  gdem::simulation sim(p, cell, gdem::hooke<double>(gdem::to_hooke_params(cal)),
                       viscous_drag(gdem::fixed_cell<double>{}, tau),
                       gdem::verlet_list<double>(0.2), dt);
  const double ke0 = sim.translational_energy();
  for (int block = 1; block <= 4; ++block) {
    sim.run(50);
    CHECK(sim.contact_count() == 0);
    const double want = ke0 * std::exp(-2.0 * sim.time() / tau);
    CHECK(sim.translational_energy() == doctest::Approx(want).epsilon(1e-11));
  }
  CHECK(sim.translational_energy() < 1e-4 * ke0); // t = 10 = 5 tau
}

namespace {
/// Records the phases of its half kicks and particle actions.
struct phase_recorder {
  using scalar_type = double;
  static constexpr bool uses_stress = false;
  std::vector<gdem::kick_phase>* kicks;
  std::vector<gdem::kick_phase>* actions;
  void half_kick(const gdem::ensemble_context<double>& c) { kicks->push_back(c.phase); }
  void act_on_particles(const gdem::ensemble_context<double>& c, gdem::particles<double>&) {
    actions->push_back(c.phase);
  }
  [[nodiscard]] mat3 velocity_gradient() const noexcept { return mat3::Zero(); }
  [[nodiscard]] bool mtk() const noexcept { return false; }
  [[nodiscard]] double cell_energy(const gdem::triclinic_cell<double>&) const noexcept {
    return 0.0;
  }
};
static_assert(gdem::acts_on_particles<phase_recorder>);
} // namespace

TEST_CASE("an ensemble sees the phase of each half kick and of each action on the particles") {
  std::vector<gdem::kick_phase> kicks, actions;
  const auto cal = gdem::calibrate_hooke<double>();
  gdem::particles<double> p;
  const gdem::triclinic_cell<double> cell(5.0, 5.0, 5.0);
  p.add(vec3(0.5, 0.5, 0.5), 1.0, density);
  gdem::simulation sim(p, cell, gdem::hooke<double>(gdem::to_hooke_params(cal)),
                       phase_recorder{&kicks, &actions}, gdem::all_pairs<double>{}, cal.dt);
  sim.run(2);
  using enum gdem::kick_phase;
  const std::vector<gdem::kick_phase> want{first, second, first, second};
  CHECK(kicks == want);
  CHECK(actions == want);
}
