// gdem/core/particles.hpp — particle storage, structure of arrays (docs/theory.md §1).
//
// Per particle: reduced position s (r = H s), peculiar velocity v' = p/m (velocity relative to the
// affine flow L r), angular velocity w, force f, torque t, radius R, mass m, moment of inertia
// I = m d^2 / 10 (solid sphere), their inverses, and a stable id (key of contact histories).
// Particles may be reordered (e.g. spatial sorting); everything physical follows the id.
#pragma once

#include "gdem/core/types.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <vector>

namespace gdem {

template <scalar T = double>
struct particles {
  static_assert(sizeof(vec3<T>) == 3 * sizeof(T), "vec3 must be three packed scalars");
  using scalar_type = T;
  using vec_array = std::vector<vec3<T>, Eigen::aligned_allocator<vec3<T>>>;

  vec_array s;      ///< reduced positions in [0,1)^3
  vec_array v;      ///< peculiar velocities p/m
  vec_array w;      ///< angular velocities
  vec_array f;      ///< forces
  vec_array torque; ///< torques
  std::vector<T> radius, mass, inv_mass, inertia, inv_inertia;
  std::vector<particle_id> id;

  [[nodiscard]] std::size_t size() const noexcept { return s.size(); }

  /// Append a solid sphere of diameter d and material density rho at reduced position s0.
  void add(const vec3<T>& s0, T diameter, T density, const vec3<T>& v0 = vec3<T>::Zero(),
           const vec3<T>& w0 = vec3<T>::Zero()) {
    detail::require(diameter > T(0), "particle.diameter", "must be > 0");
    detail::require(density > T(0), "particle.density", "must be > 0");
    const T m = density * std::numbers::pi_v<T> * diameter * diameter * diameter / T(6);
    add_with_mass(s0, diameter, m, v0, w0);
  }

  /// Append a sphere of given diameter and mass (moment of inertia m d^2 / 10).
  void add_with_mass(const vec3<T>& s0, T diameter, T m, const vec3<T>& v0 = vec3<T>::Zero(),
                     const vec3<T>& w0 = vec3<T>::Zero()) {
    detail::require(diameter > T(0), "particle.diameter", "must be > 0");
    detail::require(m > T(0), "particle.mass", "must be > 0");
    s.push_back(s0);
    v.push_back(v0);
    w.push_back(w0);
    f.push_back(vec3<T>::Zero());
    torque.push_back(vec3<T>::Zero());
    radius.push_back(diameter / T(2));
    mass.push_back(m);
    inv_mass.push_back(T(1) / m);
    const T inertia_i = m * diameter * diameter / T(10);
    inertia.push_back(inertia_i);
    inv_inertia.push_back(T(1) / inertia_i);
    id.push_back(static_cast<particle_id>(id.size()));
  }

  void clear() { *this = particles{}; }

  /// Apply a permutation: new slot k holds old particle order[k] (`order` must be a permutation
  /// of the slots).
  void permute(const std::vector<std::size_t>& order) {
    std::vector<std::uint8_t> seen;
    permute(order, seen);
  }
  /// The same in place, following the permutation's cycles; `seen` is scratch (kept by callers
  /// that sort repeatedly, so that a sort allocates nothing once it has grown).
  void permute(const std::vector<std::size_t>& order, std::vector<std::uint8_t>& seen) {
    const std::size_t n = order.size();
    // Checked before anything moves: a bad order leaves the particles as they were.
    bool ok = n == size();
    seen.assign(n, 0);
    for (std::size_t k = 0; ok && k < n; ++k) {
      ok = order[k] < n && seen[order[k]] == 0;
      if (ok)
        seen[order[k]] = 1;
    }
    detail::require(ok, "particles.permute.order", "must be a permutation of the slots");
    // Now every slot is marked 1; a slot is set back to 0 once it has been filled.
    for (std::size_t k0 = 0; k0 < n; ++k0) {
      if (seen[k0] == 0)
        continue;
      // Slot k takes the particle at order[k]; along a cycle each slot is filled from the next.
      const particle_record first = record(k0);
      std::size_t k = k0;
      for (;;) {
        seen[k] = 0;
        const std::size_t from = order[k];
        if (from == k0) {
          put(k, first);
          break;
        }
        move_slot(from, k);
        k = from;
      }
    }
  }

  [[nodiscard]] T max_radius() const {
    return radius.empty() ? T(0) : *std::max_element(radius.begin(), radius.end());
  }
  [[nodiscard]] T min_radius() const {
    return radius.empty() ? T(0) : *std::min_element(radius.begin(), radius.end());
  }
  [[nodiscard]] T min_mass() const {
    return mass.empty() ? T(0) : *std::min_element(mass.begin(), mass.end());
  }
  [[nodiscard]] T total_solid_volume() const {
    T vol = 0;
    for (T r : radius)
      vol += T(4) / T(3) * std::numbers::pi_v<T> * r * r * r;
    return vol;
  }

private:
  struct particle_record {
    vec3<T> s, v, w, f, torque;
    T radius, mass, inv_mass, inertia, inv_inertia;
    particle_id id;
  };
  [[nodiscard]] particle_record record(std::size_t k) const {
    return {s[k],    v[k],        w[k],       f[k],           torque[k], radius[k],
            mass[k], inv_mass[k], inertia[k], inv_inertia[k], id[k]};
  }
  void put(std::size_t k, const particle_record& r) {
    s[k] = r.s, v[k] = r.v, w[k] = r.w, f[k] = r.f, torque[k] = r.torque;
    radius[k] = r.radius, mass[k] = r.mass, inv_mass[k] = r.inv_mass, inertia[k] = r.inertia;
    inv_inertia[k] = r.inv_inertia, id[k] = r.id;
  }
  void move_slot(std::size_t from, std::size_t to) {
    s[to] = s[from], v[to] = v[from], w[to] = w[from], f[to] = f[from], torque[to] = torque[from];
    radius[to] = radius[from], mass[to] = mass[from], inv_mass[to] = inv_mass[from];
    inertia[to] = inertia[from], inv_inertia[to] = inv_inertia[from], id[to] = id[from];
  }
};

} // namespace gdem
