// Shared set-ups for the tests: two-sphere collisions, gases and dense packings, pair sets.
#pragma once

#include <gdem/contact/concepts.hpp>
#include <gdem/contact/frictionless.hpp>
#include <gdem/contact/hertz_mindlin.hpp>
#include <gdem/contact/hooke.hpp>
#include <gdem/core/cell.hpp>
#include <gdem/core/initial_state.hpp>
#include <gdem/core/particles.hpp>
#include <gdem/core/simulation.hpp>
#include <gdem/ensemble/concepts.hpp>
#include <gdem/ensemble/fixed_cell.hpp>
#include <gdem/neighbour/verlet_list.hpp>

#include <doctest/doctest.h>
#include <gdem/neighbour/all_pairs.hpp>
#include <gdem/neighbour/concepts.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <set>
#include <utility>
#include <vector>

namespace gdem_test {

using vec3 = gdem::vec3<double>;
using mat3 = gdem::mat3<double>;

inline constexpr double density = 6.0 / std::numbers::pi; // a sphere of diameter 1 has mass 1

/// Two spheres in a large fixed periodic cell: centre-of-mass at rest in the middle, branch vector
/// r_12 = r_1 - r_2 = `branch`, relative velocity v_1 - v_2 = `vrel` (zero total momentum).
template <class Law, class Neighbour = gdem::all_pairs<double>>
auto two_spheres(const Law& law, double dt, const vec3& branch, const vec3& vrel, double d1 = 1.0,
                 double d2 = 1.0, const vec3& w1 = vec3::Zero(), const vec3& w2 = vec3::Zero(),
                 Neighbour nb = Neighbour{}) {
  const double side = 20.0;
  const gdem::triclinic_cell<double> cell(side, side, side);
  const double m1 = density * std::numbers::pi * d1 * d1 * d1 / 6.0;
  const double m2 = density * std::numbers::pi * d2 * d2 * d2 / 6.0;
  const double mt = m1 + m2;
  const vec3 centre = vec3::Constant(0.5 * side);
  gdem::particles<double> p;
  p.add(cell.to_reduced(centre + (m2 / mt) * branch), d1, density, (m2 / mt) * vrel, w1);
  p.add(cell.to_reduced(centre - (m1 / mt) * branch), d2, density, -(m1 / mt) * vrel, w2);
  return gdem::simulation<Law, gdem::fixed_cell<double>, Neighbour>(
      std::move(p), cell, law, gdem::fixed_cell<double>{}, std::move(nb), dt);
}

/// Minimum-image branch vector r_1 - r_2 of a two-particle simulation.
template <class Sim>
vec3 branch(const Sim& sim) {
  const auto& p = sim.state();
  return sim.cell().min_image(p.s[0], p.s[1]);
}

/// Total angular momentum of an isolated pair about its centre of mass: orbital me r x v + spins.
template <class Sim>
vec3 pair_angular_momentum(const Sim& sim) {
  const auto& p = sim.state();
  const double me = p.mass[0] * p.mass[1] / (p.mass[0] + p.mass[1]);
  return me * branch(sim).cross(p.v[0] - p.v[1]) + p.inertia[0] * p.w[0] + p.inertia[1] * p.w[1];
}

/// A dense polydisperse packing: random sequential insertion at phi_insert (non-overlapping), then
/// the cell is shrunk affinely to `phi` (overlaps of up to a few per cent of a diameter), then
/// optionally tilted: H = diag(L) with off-diagonals tilt * length. Random velocities of scale v,
/// spins of scale w; total momentum is not removed (conservation is tested for any value).
struct dense_options {
  std::size_t n = 250;
  double phi = 0.6;
  double phi_insert = 0.3;
  std::uint64_t seed = 1;
  double xy = 0, xz = 0, yz = 0; // tilts as fractions of Lx, Lx, Ly
  double v = 0.05;
  double w = 0.0;
};

inline std::pair<gdem::particles<double>, gdem::triclinic_cell<double>>
dense_packing(const dense_options& o) {
  gdem::packing_options<double> po;
  po.particles = o.n;
  po.volume_fraction = o.phi_insert;
  po.seed = o.seed;
  auto [p, cell] = gdem::random_packing<double>(po);
  const double side = std::cbrt(p.total_solid_volume() / o.phi);
  mat3 h = mat3::Zero();
  h.diagonal().setConstant(side);
  h(0, 1) = o.xy * side;
  h(0, 2) = o.xz * side;
  h(1, 2) = o.yz * side;
  std::mt19937_64 g(o.seed * 7919 + 13);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.v[i] = o.v * vec3(gauss(g), gauss(g), gauss(g));
    p.w[i] = o.w * vec3(gauss(g), gauss(g), gauss(g));
  }
  (void)cell;
  return {std::move(p), gdem::triclinic_cell<double>(h)};
}

/// Unordered pair of particle ids (lower first).
using id_pair = std::pair<gdem::particle_id, gdem::particle_id>;

/// Pairs of ids within `cutoff` by brute force over the 27 neighbouring images (no minimum-image
/// formula involved): the reference for the neighbour strategies.
inline std::set<id_pair> brute_force_pairs(const gdem::particles<double>& p,
                                           const gdem::triclinic_cell<double>& c, double cutoff) {
  const std::size_t n = p.size();
  std::vector<double> r(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const vec3 ri = c.to_real(p.s[i]);
    for (int k = 0; k < 3; ++k)
      r[3 * i + static_cast<std::size_t>(k)] = ri[k];
  }
  std::vector<double> images; // the 27 lattice translations H m, m in {-1,0,1}^3
  for (int a = -1; a <= 1; ++a)
    for (int b = -1; b <= 1; ++b)
      for (int k = -1; k <= 1; ++k) {
        const vec3 t = c.h() * vec3(a, b, k);
        images.insert(images.end(), {t[0], t[1], t[2]});
      }
  std::set<id_pair> out;
  const double rc2 = cutoff * cutoff;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const double dx = r[3 * i] - r[3 * j], dy = r[3 * i + 1] - r[3 * j + 1],
                   dz = r[3 * i + 2] - r[3 * j + 2];
      for (std::size_t m = 0; m < images.size(); m += 3) {
        const double x = dx + images[m], y = dy + images[m + 1], z = dz + images[m + 2];
        if (x * x + y * y + z * z < rc2) {
          out.insert(std::minmax(p.id[i], p.id[j]));
          break;
        }
      }
    }
  return out;
}

/// Histories of a simulation keyed by the unordered id pair, in the canonical orientation (the
/// history as evaluated with the lower id first; reversed if the list orders the pair the other
/// way).
template <class Sim>
std::map<id_pair, typename Sim::law_type::history_type> histories_by_id(const Sim& sim) {
  using law = typename Sim::law_type;
  std::map<id_pair, typename law::history_type> out;
  const auto& pairs = sim.pairs();
  const auto& h = sim.history().values();
  const auto& id = sim.state().id;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (!law::is_active(h[k]))
      continue;
    const auto a = id[pairs[k].i], b = id[pairs[k].j];
    out[std::minmax(a, b)] = a < b ? h[k] : law::reversed(h[k]);
  }
  return out;
}

/// Slot of each particle id in the current storage order.
inline std::vector<std::size_t> slots_by_id(const gdem::particles<double>& p) {
  std::vector<std::size_t> slot(p.size());
  for (std::size_t k = 0; k < p.size(); ++k)
    slot[p.id[k]] = k;
  return slot;
}

/// A prescribed, constant velocity gradient (test-local ensemble, enough to make the cell move
/// and to exercise flips inside the production step).
struct prescribed_gradient {
  using scalar_type = double;
  mat3 l = mat3::Zero();
  void half_kick(const gdem::ensemble_context<double>&) noexcept {}
  static constexpr bool uses_stress = false;
  [[nodiscard]] mat3 velocity_gradient() const noexcept { return l; }
  [[nodiscard]] bool mtk() const noexcept { return false; }
  [[nodiscard]] double cell_energy(const gdem::triclinic_cell<double>&) const noexcept {
    return 0.0;
  }
};
static_assert(gdem::ensemble<prescribed_gradient>);

/// Random non-overlapping packing with random peculiar velocities of scale v (zero mean).
inline std::pair<gdem::particles<double>, gdem::triclinic_cell<double>>
gas(std::size_t n, double phi, double v, std::uint64_t seed) {
  auto [p, c] =
      gdem::random_packing<double>({.particles = n, .volume_fraction = phi, .seed = seed});
  std::mt19937_64 g(seed + 7);
  std::normal_distribution<double> nd(0, v);
  vec3 mean = vec3::Zero();
  for (auto& vi : p.v) {
    vi = vec3(nd(g), nd(g), nd(g));
    mean += vi;
  }
  mean /= double(p.size());
  for (auto& vi : p.v)
    vi -= mean;
  return {std::move(p), std::move(c)};
}

/// A jammed elastic packing in mechanical equilibrium: random insertion at phi = 0.3, affine
/// compression to phi = 0.68 (above frictionless jamming, ~0.64), then relaxed with the FIRE
/// minimiser (Bitzek et al. 2006) driven by the production step (frictionless Hooke) until every
/// force is below 1e-6 kn a (typical contact forces ~1e-2). Computed once and shared.
inline const std::pair<gdem::particles<double>, gdem::triclinic_cell<double>>& jammed_packing() {
  static const auto packing = [] {
    dense_options o;
    o.n = 200;
    o.phi = 0.68;
    o.v = 0.0;
    o.seed = 18;
    auto [p, cell] = dense_packing(o);
    const auto cal = gdem::calibrate_hooke<double>(0.0, 1.0, 1.0, 0.0);
    // A minimiser may take longer steps than the dynamics: 4 x 0.02 tc (dt omega_max = 0.3).
    gdem::simulation relax(p, cell, gdem::frictionless<double>({1.0, 0.0}),
                           gdem::fixed_cell<double>{}, gdem::verlet_list<double>(0.3),
                           4.0 * cal.dt);
    double alpha = 0.1, fmax = 1.0;
    int uphill_free = 0;
    for (int k = 0; k < 30000 && fmax > 1e-6; ++k) {
      relax.step();
      auto& s = relax.state();
      double power = 0, v2 = 0, f2 = 0;
      fmax = 0;
      for (std::size_t i = 0; i < s.size(); ++i) {
        power += s.f[i].dot(s.v[i]);
        v2 += s.v[i].squaredNorm();
        f2 += s.f[i].squaredNorm();
        fmax = std::max(fmax, s.f[i].norm());
      }
      if (power <= 0) { // going uphill: stop
        for (auto& v : s.v)
          v.setZero();
        alpha = 0.1;
        uphill_free = 0;
      } else { // steer the velocity towards the force
        const double ratio = std::sqrt(v2 / f2);
        for (std::size_t i = 0; i < s.size(); ++i)
          s.v[i] = (1 - alpha) * s.v[i] + alpha * ratio * s.f[i];
        if (++uphill_free > 5)
          alpha *= 0.99;
      }
    }
    REQUIRE(fmax <= 1e-6);
    return std::pair{relax.state(), cell};
  }();
  return packing;
}

template <class Law>
Law elastic_law();
template <>
inline gdem::frictionless<double> elastic_law() {
  return gdem::frictionless<double>({1.0, 0.0});
}
template <>
inline gdem::hooke<double> elastic_law() {
  return gdem::hooke<double>(
      gdem::to_hooke_params(gdem::calibrate_hooke<double>(0.0, 1.0, 1.0, 0.0, 1.0, 0.0)));
}
template <>
inline gdem::hertz_mindlin<double> elastic_law() {
  gdem::hertz_mindlin<double>::params p; // kn = kt = 1, no damping, mu_s = 0
  return gdem::hertz_mindlin<double>(p);
}

/// The paper's calibration (mu_s = 0.3) of any law with Law::params: Coulomb friction and
/// damping (a frictionless law: damping only).
template <class Law>
Law damped_friction_law() {
  const auto cal = gdem::calibrate_hooke<double>(0.3);
  typename Law::params prm;
  prm.kn = cal.kn;
  prm.gamma_n = cal.gamma_n;
  if constexpr (requires { prm.mu_s; }) {
    prm.kt = cal.kt;
    prm.gamma_t = cal.gamma_t;
    prm.mu_s = cal.mu_s;
  }
  return Law(prm);
}

} // namespace gdem_test
