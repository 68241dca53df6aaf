// gdem/core/linalg.hpp — small dense helpers: matrix exponential, spectral norm, symmetric part.
#pragma once

#include "gdem/core/types.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

namespace gdem {

/// exp(A) for a 3x3 matrix by scaling and squaring with a Taylor series. The cell and velocity
/// updates use it with |A| ~ |L| dt << 1, where the series converges in a few terms to round-off.
template <scalar T>
mat3<T> expm(const mat3<T>& a) {
  const T norm = a.cwiseAbs().rowwise().sum().maxCoeff(); // infinity norm
  int squarings = 0;
  if (norm > T(0.5))
    squarings = static_cast<int>(std::ceil(std::log2(norm / T(0.5))));
  const mat3<T> x = a / std::ldexp(T(1), squarings);
  mat3<T> result = mat3<T>::Identity();
  mat3<T> term = mat3<T>::Identity();
  for (int k = 1; k <= 30; ++k) {
    term = term * x / T(k);
    result += term;
    if (term.cwiseAbs().maxCoeff() <= std::numeric_limits<T>::epsilon() * T(1e-3))
      break;
  }
  for (int s = 0; s < squarings; ++s)
    result = result * result;
  return result;
}

/// Largest singular value ||A||_2.
template <scalar T>
T spectral_norm(const mat3<T>& a) {
  const mat3<T> ata = a.transpose() * a;
  Eigen::SelfAdjointEigenSolver<mat3<T>> es(ata, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(T(0), es.eigenvalues().maxCoeff()));
}

/// A v for upper-triangular A (6 multiplications).
template <scalar T>
GDEM_ALWAYS_INLINE vec3<T> upper_mul(const mat3<T>& a, const vec3<T>& v) noexcept {
  return {a(0, 0) * v[0] + a(0, 1) * v[1] + a(0, 2) * v[2], a(1, 1) * v[1] + a(1, 2) * v[2],
          a(2, 2) * v[2]};
}

template <scalar T>
mat3<T> sym(const mat3<T>& a) {
  return T(0.5) * (a + a.transpose());
}

} // namespace gdem
