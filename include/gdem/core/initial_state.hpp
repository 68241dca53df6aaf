// gdem/core/initial_state.hpp — random non-overlapping polydisperse spheres (docs/theory.md §1).
//
// Diameters uniform in [d_min, d_max] (paper: [0.9, 1.1] a), material density rho (reduced:
// 6/pi, so a sphere of diameter a has mass 1), placed by random sequential insertion in a cubic
// cell whose side gives the requested solid volume fraction (paper: 0.05). Velocities are zero.
// Reproducible from the seed on every platform: the generator is std::mt19937_64 (fully specified
// by the standard) and uniform variates are built from its bits, not from std distributions.
#pragma once

#include "gdem/core/cell.hpp"
#include "gdem/core/particles.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <utility>
#include <vector>

namespace gdem {

template <scalar T = double>
struct packing_options {
  std::size_t particles = 1000;
  T volume_fraction = T(0.05);
  std::uint64_t seed = 1;
  T d_min = T(0.9);
  T d_max = T(1.1);
  T density = T(6) / std::numbers::pi_v<T>;
  std::size_t max_attempts_per_particle = 20000;
};

namespace detail {
/// Uniform double in [0,1) from 53 random bits (platform independent).
inline double uniform01(std::mt19937_64& g) {
  return static_cast<double>(g() >> 11) * 0x1.0p-53;
}
} // namespace detail

template <scalar T = double>
std::pair<particles<T>, triclinic_cell<T>> random_packing(const packing_options<T>& o) {
  detail::require(o.particles >= 2, "system.particles", "need at least 2 particles");
  detail::require(o.volume_fraction > T(0) && o.volume_fraction <= T(0.35),
                  "system.initial_volume_fraction",
                  "must be in (0, 0.35]: random sequential insertion cannot reach dense states");
  detail::require(o.d_min > T(0) && o.d_max >= o.d_min, "system.diameter_range",
                  "need 0 < d_min <= d_max");
  detail::require(o.density > T(0), "system.density", "must be > 0");
  std::mt19937_64 gen(o.seed);
  std::vector<T> d(o.particles);
  T solid = 0;
  for (auto& di : d) {
    di = o.d_min + (o.d_max - o.d_min) * T(detail::uniform01(gen));
    solid += std::numbers::pi_v<T> * di * di * di / T(6);
  }
  const T side = std::cbrt(solid / o.volume_fraction);
  triclinic_cell<T> cell(side, side, side);
  // Grid of bins at least d_max wide for overlap checks.
  const int nb = std::max(1, static_cast<int>(std::floor(side / o.d_max)));
  std::vector<std::vector<std::uint32_t>> bins(static_cast<std::size_t>(nb * nb * nb));
  auto bin_index = [&](const vec3<T>& s, int& bx, int& by, int& bz) {
    bx = std::min(nb - 1, static_cast<int>(s[0] * T(nb)));
    by = std::min(nb - 1, static_cast<int>(s[1] * T(nb)));
    bz = std::min(nb - 1, static_cast<int>(s[2] * T(nb)));
  };
  particles<T> p;
  std::vector<vec3<T>> pos;
  pos.reserve(o.particles);
  for (std::size_t i = 0; i < o.particles; ++i) {
    bool placed = false;
    for (std::size_t attempt = 0; attempt < o.max_attempts_per_particle && !placed; ++attempt) {
      vec3<T> s;
      for (int k = 0; k < 3; ++k)
        s[k] = T(detail::uniform01(gen));
      int bx, by, bz;
      bin_index(s, bx, by, bz);
      bool ok = true;
      for (int dz = -1; dz <= 1 && ok; ++dz)
        for (int dy = -1; dy <= 1 && ok; ++dy)
          for (int dx = -1; dx <= 1 && ok; ++dx) {
            const int b =
                (bx + dx + nb) % nb + nb * ((by + dy + nb) % nb + nb * ((bz + dz + nb) % nb));
            for (std::uint32_t j : bins[static_cast<std::size_t>(b)]) {
              const T rs = T(0.5) * (d[i] + d[j]);
              if (cell.min_image(s, pos[j]).squaredNorm() < rs * rs) {
                ok = false;
                break;
              }
            }
          }
      if (!ok)
        continue;
      bins[static_cast<std::size_t>(bx + nb * (by + nb * bz))].push_back(
          static_cast<std::uint32_t>(i));
      pos.push_back(s);
      p.add(s, d[i], o.density);
      placed = true;
    }
    if (!placed) {
      std::ostringstream os;
      os << "volume fraction " << o.volume_fraction << " is too high to insert " << o.particles
         << " non-overlapping spheres (failed at particle " << i << "); use a lower value";
      throw parameter_error("system.initial_volume_fraction", os.str());
    }
  }
  return {std::move(p), std::move(cell)};
}

} // namespace gdem
