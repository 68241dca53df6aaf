// gdem/measure/fabric.hpp — deviatoric fabric tensor A, Na0 and the misalignment angle theta_c
// (docs/theory.md §5).
//
//   A = (15/2) (<n n> - I/3) over the Nc network contacts (force-bearing, both ends non-rattlers;
//       gdem/measure/contacts.hpp), normalised so that the contact-normal density is
//       P(n) = (1 + A:nn)/(4 pi) to second order. The sign of n does not matter.
//   Na0 = A_zz - (A_xx + A_yy)/2          (paper's frame: vorticity along z)
//   theta_c = arccos |d3_hat . a1_hat| in [0, pi/2], d3_hat the compressive axis of D (most
//       negative eigenvalue), a1_hat the major eigenvector of P A P, P = d1_hat d1_hat^T +
//       d3_hat d3_hat^T. P A P is degenerate (eigenvalue 0 along d2_hat), so a1_hat is taken as the
//       major eigenvector of the 2x2 restriction of A to the flow plane spanned by (d1_hat,
//       d3_hat): the same vector whenever the in-plane major eigenvalue is positive, and still the
//       in-plane axis when both in-plane eigenvalues are negative (A concentrated along vorticity).
// With no network contact, A is NaN (not silently isotropic): check n_contacts.
// The fabric_accumulator can be fed from the force loop directly when rattlers are not needed.
#pragma once

#include "gdem/measure/contacts.hpp"
#include "gdem/measure/rheology.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <type_traits>

namespace gdem {

/// Running sum of n n^T; tensor() gives A.
template <scalar T = double>
class fabric_accumulator {
public:
  void add(const vec3<T>& n) noexcept {
    sum_nn_ += n * n.transpose();
    ++count_;
  }
  void clear() noexcept {
    sum_nn_.setZero();
    count_ = 0;
  }
  [[nodiscard]] std::size_t count() const noexcept { return count_; }
  /// <n n> (trace 1 for unit normals).
  [[nodiscard]] mat3<T> second_moment() const {
    if (count_ == 0)
      return mat3<T>::Constant(std::numeric_limits<T>::quiet_NaN());
    return sum_nn_ / T(count_);
  }
  /// A = (15/2)(<n n> - I/3).
  [[nodiscard]] mat3<T> tensor() const {
    return T(7.5) * (second_moment() - mat3<T>::Identity() / T(3));
  }

private:
  mat3<T> sum_nn_ = mat3<T>::Zero();
  std::size_t count_ = 0;
};

template <scalar T = double>
struct fabric {
  mat3<T> tensor = mat3<T>::Zero(); ///< A
  std::size_t n_contacts = 0;       ///< contacts in the average (Nc)
  T na0 = 0;                        ///< Na0 = A_zz - (A_xx + A_yy)/2
};

/// Na0 = A_zz - (A_xx + A_yy)/2.
template <scalar T>
[[nodiscard]] T fabric_vorticity_anisotropy(const mat3<T>& a) noexcept {
  return a(2, 2) - T(0.5) * (a(0, 0) + a(1, 1));
}

namespace detail {
/// The fabric of an accumulated set of normals: A, the count, Na0.
template <scalar T>
fabric<T> make_fabric(const fabric_accumulator<T>& acc) {
  fabric<T> f;
  f.tensor = acc.tensor();
  f.n_contacts = acc.count();
  f.na0 = fabric_vorticity_anisotropy(f.tensor);
  return f;
}
} // namespace detail

/// A over the network contacts: F_n > 0 and neither end a rattler (`is_rattler` from
/// count_contacts, size N).
template <contact_list R, scalar T = contact_scalar_t<R>>
fabric<T> fabric_tensor(const R& contacts, std::span<const std::uint8_t> is_rattler) {
  fabric_accumulator<T> acc;
  for (const auto& c : contacts) {
    detail::require(c.i < is_rattler.size() && c.j < is_rattler.size(), "contacts",
                    "particle index out of range of the rattler mask");
    if (is_network_contact(c, is_rattler))
      acc.add(c.n);
  }
  return detail::make_fabric(acc);
}

/// A from bare unit normals (every normal counts).
template <scalar T>
fabric<T> fabric_tensor_from_normals(std::span<const vec3<T>> normals) {
  fabric_accumulator<T> acc;
  for (const auto& n : normals)
    acc.add(n);
  return detail::make_fabric(acc);
}

/// theta_c in radians, [0, pi/2]: the angle in the flow plane between the compressive axis d3_hat
/// and the major in-plane fabric axis (header comment). d1_hat, d3_hat orthonormal.
template <scalar T>
[[nodiscard]] T misalignment_angle(const mat3<T>& a, const vec3<T>& d1_hat, const vec3<T>& d3_hat) {
  Eigen::Matrix<T, 2, 2> m;
  m(0, 0) = d1_hat.dot(a * d1_hat);
  m(1, 1) = d3_hat.dot(a * d3_hat);
  m(0, 1) = m(1, 0) = T(0.5) * (d1_hat.dot(a * d3_hat) + d3_hat.dot(a * d1_hat));
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<T, 2, 2>> es(m);
  const Eigen::Matrix<T, 2, 1> major = es.eigenvectors().col(1); // ascending: col 1 is major
  // a1_hat = major(0) d1_hat + major(1) d3_hat, so d3_hat . a1_hat = major(1).
  const T c = std::min(T(1), std::abs(major(1)) / major.norm());
  return std::acos(c);
}

/// theta_c against the axes of a strain-rate tensor D (d1_hat, d3_hat from
/// symmetric_principal_axes).
template <scalar T>
[[nodiscard]] T misalignment_angle(const mat3<T>& a, const mat3<T>& strain_rate) {
  const principal_axes<T> ax = symmetric_principal_axes(strain_rate);
  return misalignment_angle<T>(a, ax.axes.col(0), ax.axes.col(2));
}

template <scalar T>
[[nodiscard]] constexpr T to_degrees(T radians) noexcept {
  return radians * T(180) / std::numbers::pi_v<T>;
}

/// Everything of section 5 that the contact list gives, in one call for a sampling step.
template <scalar T = double>
struct microstructure {
  contact_counts<T> counts{};
  fabric<T> fab{};
  T theta_c = 0; ///< misalignment angle [rad], NaN when the fabric is undefined
};

template <contact_list R, scalar T = contact_scalar_t<R>>
microstructure<T> measure_microstructure(const R& contacts, std::size_t n_particles,
                                         const std::type_identity_t<mat3<T>>& strain_rate,
                                         const contact_options& opt = {}) {
  std::vector<std::uint8_t> is_rattler;
  std::vector<std::uint32_t> degree;
  microstructure<T> m;
  m.counts = count_contacts(contacts, n_particles, is_rattler, degree, opt);
  m.fab = fabric_tensor(contacts, std::span<const std::uint8_t>(is_rattler));
  m.theta_c = m.fab.n_contacts > 0 ? misalignment_angle<T>(m.fab.tensor, strain_rate)
                                   : std::numeric_limits<T>::quiet_NaN();
  return m;
}

} // namespace gdem
