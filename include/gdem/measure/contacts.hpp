// gdem/measure/contacts.hpp — force-bearing contacts, rattlers and coordination numbers
// (docs/theory.md §5) from a contact list filled on sampling steps.
//
// Input: one contact_record per touching pair (i, j, unit normal n, signed normal force F_n as the
// contact law returns it, damping included). On sampling steps the caller converts the output of
// simulation::sample_contacts (one pass over the pair list) and hands it over as a span;
// the analysis does one pass over the list plus O(N) work, with caller-owned buffers available.
//   force-bearing: F_n > 0
//   rattler:       a particle with fewer than min_contacts (default 2) force-bearing contacts.
//                  single_pass (the paper): counted once over all force-bearing contacts;
//                  iterative: contacts to rattlers are dropped and the count repeated until no
//                  new rattler appears.
//   Nc  = force-bearing contacts whose two particles are both non-rattlers
//   Z   = 2 N_fb / N          (all force-bearing contacts, all particles)
//   Z2  = 2 Nc / (N - Nr)     (NaN when every particle is a rattler)
// Any contiguous range of contact_record<T> is accepted (contact_list).
// Particle indices are positions 0..N-1 in the caller's arrays (not ids); each pair appears once.
#pragma once

#include "gdem/core/types.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <ranges>
#include <span>
#include <string>
#include <vector>

namespace gdem {

/// One touching pair as the force loop sees it.
template <scalar T = double>
struct contact_record {
  using scalar_type = T;
  std::uint32_t i = 0;         ///< index of the first particle
  std::uint32_t j = 0;         ///< index of the second particle
  vec3<T> n = vec3<T>::Zero(); ///< unit normal (j -> i; the sign does not matter for the fabric)
  T normal_force = 0;          ///< F_n, signed (> 0 repulsive)
};

namespace detail {
template <class X>
inline constexpr bool is_contact_record_v = false;
template <class T>
inline constexpr bool is_contact_record_v<contact_record<T>> = true;
} // namespace detail

/// Any contiguous sized range of contact_record (std::vector, std::span, std::array, ...).
template <class R>
concept contact_list = std::ranges::contiguous_range<R> && std::ranges::sized_range<R> &&
    detail::is_contact_record_v<std::remove_cv_t<std::ranges::range_value_t<R>>>;

template <contact_list R>
using contact_scalar_t = typename std::remove_cv_t<std::ranges::range_value_t<R>>::scalar_type;

enum class rattler_removal {
  single_pass, ///< one count over all force-bearing contacts (the paper)
  iterative    ///< repeat, ignoring contacts to rattlers, until no new rattler appears
};

struct contact_options {
  std::size_t min_contacts = 2; ///< fewer force-bearing contacts than this makes a rattler
  rattler_removal removal = rattler_removal::single_pass;
};

template <scalar T = double>
struct contact_counts {
  std::size_t n_particles = 0;     ///< N
  std::size_t n_records = 0;       ///< contacts handed in (touching pairs)
  std::size_t n_force_bearing = 0; ///< contacts with F_n > 0
  std::size_t n_rattlers = 0;      ///< Nr
  std::size_t n_network = 0;       ///< Nc: force-bearing, both ends non-rattlers
  std::size_t passes = 0;          ///< rattler passes done (1 for single_pass)
  T coordination = 0;              ///< Z = 2 N_fb / N
  T coordination_nonrattler = 0;   ///< Z2 = 2 Nc / (N - Nr)
};

/// True when the contact bears load and joins two non-rattlers (it counts in Nc and in the fabric).
template <scalar T>
[[nodiscard]] inline bool is_network_contact(const contact_record<T>& c,
                                             std::span<const std::uint8_t> is_rattler) noexcept {
  return c.normal_force > T(0) && !is_rattler[c.i] && !is_rattler[c.j];
}

/// Counts of section 5. `is_rattler` (resized to N; 1 = rattler) and `degree` (per-particle
/// force-bearing contact count of the last pass) are caller-owned buffers, reused across calls.
template <contact_list R, scalar T = contact_scalar_t<R>>
contact_counts<T>
count_contacts(const R& contacts, std::size_t n_particles, std::vector<std::uint8_t>& is_rattler,
               std::vector<std::uint32_t>& degree, const contact_options& opt = {}) {
  detail::require(n_particles > 0, "contacts.n_particles", "must be > 0");
  detail::require(n_particles <= std::numeric_limits<std::uint32_t>::max(), "contacts.n_particles",
                  "must fit in 32 bits");
  for (const auto& c : contacts) {
    detail::require(c.i < n_particles && c.j < n_particles, "contacts",
                    "particle index out of range (" + std::to_string(c.i) + ", " +
                        std::to_string(c.j) + ") for N = " + std::to_string(n_particles));
    detail::require(c.i != c.j, "contacts", "a particle cannot touch itself");
  }
  is_rattler.assign(n_particles, 0);
  degree.assign(n_particles, 0);

  contact_counts<T> out;
  out.n_particles = n_particles;
  out.n_records = contacts.size();

  // Each pass counts the force-bearing contacts between current non-rattlers; the first pass has
  // no rattlers yet, so it counts every force-bearing contact.
  for (;;) {
    ++out.passes;
    std::fill(degree.begin(), degree.end(), 0u);
    for (const auto& c : contacts) {
      if (is_network_contact(c, is_rattler)) {
        ++degree[c.i];
        ++degree[c.j];
      }
    }
    bool changed = false;
    for (std::size_t k = 0; k < n_particles; ++k) {
      if (!is_rattler[k] && degree[k] < opt.min_contacts) {
        is_rattler[k] = 1;
        changed = true;
      }
    }
    if (opt.removal == rattler_removal::single_pass || !changed)
      break;
  }

  const std::span<const std::uint8_t> rat(is_rattler);
  for (const auto& c : contacts) {
    if (c.normal_force > T(0))
      ++out.n_force_bearing;
    if (is_network_contact(c, rat))
      ++out.n_network;
  }
  for (auto r : is_rattler)
    out.n_rattlers += r;
  out.coordination = T(2) * T(out.n_force_bearing) / T(n_particles);
  const std::size_t live = n_particles - out.n_rattlers;
  out.coordination_nonrattler =
      live > 0 ? T(2) * T(out.n_network) / T(live) : std::numeric_limits<T>::quiet_NaN();
  return out;
}

/// Convenience overload that allocates its buffers.
template <contact_list R, scalar T = contact_scalar_t<R>>
contact_counts<T> count_contacts(const R& contacts, std::size_t n_particles,
                                 const contact_options& opt = {}) {
  std::vector<std::uint8_t> is_rattler;
  std::vector<std::uint32_t> degree;
  return count_contacts(contacts, n_particles, is_rattler, degree, opt);
}

} // namespace gdem
