// gdem/integrate/detail/contact_scan.hpp — passes over the pair list outside the step: the
// touching pairs for sampling (fabric, coordination) and the elastic energy of the contacts.
// They read the particles, the cell and the histories and change nothing.
#pragma once

#include "gdem/contact/concepts.hpp"
#include "gdem/contact/history.hpp"
#include "gdem/core/cell.hpp"
#include "gdem/core/pair_list.hpp"
#include "gdem/core/particles.hpp"
#include "gdem/integrate/detail/force_kernel.hpp"

#include <cmath>
#include <cstdint>
#include <vector>

namespace gdem::detail {

/// One touching pair as seen by a sampling pass.
template <scalar T>
struct contact_sample {
  std::uint32_t i, j;
  vec3<T> normal; ///< unit normal from j to i
  vec3<T> branch; ///< r_ij (minimum image)
  T normal_force; ///< F_n, damping included (> 0: force bearing)
};

/// The distance within which the pair (i, j) interacts under the law's rule.
template <class Law, scalar T>
[[nodiscard]] T interaction_distance(const Law& law, const particles<T>& p, std::uint32_t i,
                                     std::uint32_t j) {
  T d = p.radius[i] + p.radius[j];
  if constexpr (reaches_beyond_contact<Law>)
    d += law.reach_beyond_contact();
  return d;
}

/// Every touching pair with its normal and normal force, evaluated with velocity gradient l on
/// copies of the histories.
template <class Law, scalar T>
void sample_contacts(const Law& law, const particles<T>& p, const triclinic_cell<T>& cell,
                     const mat3<T>& l, const pair_vector& pairs,
                     const contact_history<Law>& history, std::vector<contact_sample<T>>& out) {
  out.clear();
  const auto& hist = history.values();
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const std::uint32_t i = pairs[k].i, j = pairs[k].j;
    const vec3<T> r = cell.min_image(p.s[i], p.s[j]);
    const T rsum = interaction_distance(law, p, i, j);
    const T d2 = r.squaredNorm();
    if (d2 >= rsum * rsum)
      continue;
    const T dist = std::sqrt(d2);
    const contact_geometry<T> g = pair_geometry<Law::needs_spin, T>(p, i, j, r, dist, l, true);
    auto h = hist[k];
    const contact_result<T> c = law.evaluate(g, h, T(0));
    out.push_back({i, j, g.n, r, c.normal_force});
  }
}

/// Elastic energy stored in the contacts (current positions and histories).
template <class Law, scalar T>
[[nodiscard]] T contact_energy(const Law& law, const particles<T>& p, const triclinic_cell<T>& cell,
                               const pair_vector& pairs, const contact_history<Law>& history) {
  T e = 0;
  const auto& hist = history.values();
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const std::uint32_t i = pairs[k].i, j = pairs[k].j;
    const vec3<T> r = cell.min_image(p.s[i], p.s[j]);
    const T dist = r.norm();
    if (dist >= interaction_distance(law, p, i, j))
      continue;
    const contact_geometry<T> g =
        pair_geometry<Law::needs_spin, T>(p, i, j, r, dist, mat3<T>::Zero(), false);
    if constexpr (Law::has_history)
      e += law.energy(g, hist[k]);
    else
      e += law.energy(g, contact_history<Law>::zero());
  }
  return e;
}

} // namespace gdem::detail
