// cohesive_spring.hpp — a cohesive contact law written outside the library: a linear
// spring-dashpot while the spheres overlap, plus a constant pull-off force f_c while their
// surfaces are less than a cohesion distance d_c apart.
//
//   delta = R_i + R_j - |r_ij|;   F_n = kn delta - gamma_n m_eff v_n - f_c   (delta > 0)
//                                 F_n = -f_c                                (-d_c < delta <= 0)
// F_n > 0 is repulsive. The law states its interaction rule through reach_beyond_contact() = d_c:
// the force pass evaluates it for every pair with |r_ij| < R_i + R_j + d_c and the neighbour
// cutoff grows by d_c. It keeps no history and needs no spins, so the kernel evaluates it one
// contact at a time through evaluate().
#pragma once

#include <gdem/contact/concepts.hpp>

#include <cmath>

template <gdem::scalar T = double>
struct cohesive_spring {
  using scalar_type = T;
  using history_type = gdem::no_history;
  static constexpr bool has_history = false;
  static constexpr bool needs_spin = false;

  T kn = T(1);        ///< normal stiffness [kn]
  T gamma_n = T(0.5); ///< normal damping rate [sqrt(kn/m)], multiplied by the effective mass
  T f_c = T(1e-3);    ///< pull-off force [kn a]
  T d_c = T(0.05);    ///< cohesion distance beyond contact [a]

  /// The interaction rule: pairs interact up to d_c beyond contact.
  [[nodiscard]] T reach_beyond_contact() const noexcept { return d_c; }

  [[nodiscard]] gdem::contact_result<T> evaluate(const gdem::contact_geometry<T>& g,
                                                 gdem::no_history&, T) const noexcept {
    T fn = -f_c;
    if (g.delta > T(0))
      fn += kn * g.delta - gamma_n * g.meff * g.vij.dot(g.n);
    return {fn * g.n, gdem::vec3<T>::Zero(), gdem::vec3<T>::Zero(), fn};
  }
  /// U(delta) with F_n = dU/d delta and U = 0 at delta = -d_c.
  [[nodiscard]] T energy(const gdem::contact_geometry<T>& g, const gdem::no_history&) const {
    const T e = -f_c * (g.delta + d_c);
    return g.delta > T(0) ? e + T(0.5) * kn * g.delta * g.delta : e;
  }
  static bool is_active(const gdem::no_history&) noexcept { return false; }
  static gdem::no_history reversed(const gdem::no_history& h) noexcept { return h; }
  /// The normal mode of a pair of effective mass m (the time step check).
  [[nodiscard]] T max_frequency(T m, T) const { return std::sqrt(kn / m); }
};

static_assert(gdem::contact_law<cohesive_spring<double>>);
static_assert(gdem::reaches_beyond_contact<cohesive_spring<double>>);
