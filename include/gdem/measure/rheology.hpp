// gdem/measure/rheology.hpp — stress ratios and flow-type measures from a (block-averaged) stress
// tensor sigma and velocity gradient L (docs/theory.md §5).
//
// Inputs: sigma, compressive positive (pressure-tensor convention, docs/theory.md §4), and
// L_ij = dv_i/dx_j. Both should be averaged over the same block; the ratios are nonlinear, so they
// are computed from averages, not averaged per sample.
//   D = (L + L^T)/2,  W = (L - L^T)/2,  gamma_dot = |D| = sqrt(D:D/2),  p = tr(sigma)/3
//   tau  = -sigma:D / (2 gamma_dot)                      mu_1 = tau/p
//   mu_2 = (3/(2 gamma_dot^2)) sigma:(D^2 - tr(D^2)/3 I) / p
//   mu_3 = sigma:(D W - W D) / (8 gamma_dot^2 p)
//   N1/tau = 4 mu_3/mu_1,  N0/tau = -mu_2/mu_1            (not the paper's eqs 5.3/5.4: see THEORY)
//   d1 >= d2 >= d3 eigenvalues of D, planarity d2/d1, d3/d1 (planar flow: 0 and -1)
//   beta = (1/gamma_dot) W:G / G:G,  G = d3_hat d1_hat^T - d1_hat d3_hat^T  (reported as |beta|)
//   I = gamma_dot a / sqrt(p/rho)  — the paper's inertial number, built on |D|: for simple shear
//       with L_xy = g it is half the one built on g (GDR MiDi, LAMMPS erate).
// The ratios are frame-indifferent, so they hold for simple shear in any orientation; they identify
// the model's coefficients only for viscometric flow (d2/d1 ~ 0, |beta| ~ 1), reported beside them.
// Arrested flow (gamma_dot <= min_shear_rate or I <= min_inertial_number): flowing = false, every
// rate-normalised field is NaN, and the stress-based ratios (always filled) are the answer:
//   |sigma_xy|/p,  (sigma_yy - sigma_xx)/p,  (2 sigma_zz - sigma_xx - sigma_yy)/(2p)
// (these assume the paper's frame: flow x, gradient y, vorticity z).
// tau <= 0 in a flowing state (energy injected by the stress) is reported as is, with
// dissipative = false, never hidden.
// Eigenvector signs: each axis has its largest-magnitude component positive (deterministic; the
// physics here is sign-blind: |beta|, theta_c).
#pragma once

#include "gdem/core/types.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <numbers>

namespace gdem {

/// Eigen-decomposition of a symmetric 3x3 tensor, eigenvalues in descending order.
template <scalar T = double>
struct principal_axes {
  vec3<T> values = vec3<T>::Zero(); ///< lambda_1 >= lambda_2 >= lambda_3
  mat3<T> axes = mat3<T>::Zero();   ///< column k is the unit eigenvector of values(k)
};

/// Principal axes of sym(m) (only the symmetric part is used), descending, with the sign rule of
/// the header comment.
template <scalar T>
principal_axes<T> symmetric_principal_axes(const mat3<T>& m) {
  const mat3<T> s = T(0.5) * (m + m.transpose());
  Eigen::SelfAdjointEigenSolver<mat3<T>> es(s);
  principal_axes<T> out;
  for (int k = 0; k < 3; ++k) {
    out.values(k) = es.eigenvalues()(2 - k); // Eigen sorts ascending
    vec3<T> v = es.eigenvectors().col(2 - k);
    Eigen::Index imax = 0;
    v.cwiseAbs().maxCoeff(&imax);
    if (v(imax) < T(0))
      v = -v;
    out.axes.col(k) = v;
  }
  return out;
}

template <scalar T = double>
struct rheology_options {
  T diameter = T(1);                        ///< a, mean particle diameter [length]
  T density = T(6) / std::numbers::pi_v<T>; ///< rho, material density [mass/length^3]
  T min_shear_rate = T(0);                  ///< flowing needs gamma_dot > this [1/time]
  T min_inertial_number = T(1e-7);          ///< ... and I > this [-]
};

/// Everything section 5 derives from (sigma, L). Symbols in the comments are those of
/// docs/theory.md.
template <scalar T = double>
struct rheology {
  mat3<T> strain_rate = mat3<T>::Zero(); ///< D = (L + L^T)/2
  mat3<T> spin = mat3<T>::Zero();        ///< W = (L - L^T)/2
  T shear_rate = 0;                      ///< gamma_dot = |D| = sqrt(D:D/2)
  T pressure = 0;                        ///< p = tr(sigma)/3
  T inertial_number = 0;                 ///< I = gamma_dot a / sqrt(p/rho) (paper's definition)
  bool flowing = false;                  ///< gamma_dot and I above their thresholds
  bool dissipative = false;              ///< tau > 0 (false with flowing: flag, see header)

  // rate-normalised ratios: NaN when !flowing
  T shear_stress = 0;        ///< tau = -sigma:D/(2 gamma_dot)
  T mu1 = 0;                 ///< mu_1 = tau/p, shear stress ratio
  T mu2 = 0;                 ///< mu_2, normal-stress coefficient along D^2
  T mu3 = 0;                 ///< mu_3, normal-stress coefficient along D W - W D
  T n1_over_tau = 0;         ///< N1/tau = 4 mu_3/mu_1
  T n0_over_tau = 0;         ///< N0/tau = -mu_2/mu_1
  T planarity_d2 = 0;        ///< d2/d1
  T planarity_d3 = 0;        ///< d3/d1
  T vorticity_parameter = 0; ///< |beta|

  principal_axes<T> d_axes{}; ///< d1 >= d2 >= d3 and d1_hat, d2_hat, d3_hat (always filled)

  // stress-based ratios in the paper's frame (always filled; the answer when !flowing)
  T stress_shear_ratio = 0; ///< |sigma_xy|/p
  T stress_n1_ratio = 0;    ///< (sigma_yy - sigma_xx)/p
  T stress_n0_ratio = 0;    ///< (2 sigma_zz - sigma_xx - sigma_yy)/(2p)
};

/// The section-5 observables from sigma (compressive positive) and L. Throws parameter_error when
/// an input is not finite or p <= 0 (ratios to p are then meaningless).
template <scalar T>
rheology<T> compute_rheology(const mat3<T>& sigma, const mat3<T>& velocity_gradient,
                             const rheology_options<T>& opt = {}) {
  detail::require(sigma.allFinite(), "sigma", "stress tensor must be finite");
  detail::require(velocity_gradient.allFinite(), "L", "velocity gradient must be finite");
  detail::require(opt.diameter > T(0), "rheology.diameter", "must be > 0");
  detail::require(opt.density > T(0), "rheology.density", "must be > 0");
  const T nan = std::numeric_limits<T>::quiet_NaN();

  rheology<T> r;
  const mat3<T>& l = velocity_gradient;
  r.strain_rate = T(0.5) * (l + l.transpose());
  r.spin = T(0.5) * (l - l.transpose());
  const mat3<T>& d = r.strain_rate;
  const mat3<T>& w = r.spin;
  r.shear_rate = std::sqrt(d.cwiseAbs2().sum() / T(2));
  r.pressure = sigma.trace() / T(3);
  const T p = r.pressure;
  detail::require(p > T(0), "sigma", "pressure tr(sigma)/3 must be > 0");

  r.inertial_number = r.shear_rate * opt.diameter / std::sqrt(p / opt.density);
  r.d_axes = symmetric_principal_axes(d);

  r.stress_shear_ratio = std::abs(T(0.5) * (sigma(0, 1) + sigma(1, 0))) / p;
  r.stress_n1_ratio = (sigma(1, 1) - sigma(0, 0)) / p;
  r.stress_n0_ratio = (T(2) * sigma(2, 2) - sigma(0, 0) - sigma(1, 1)) / (T(2) * p);

  r.flowing = r.shear_rate > opt.min_shear_rate && r.inertial_number > opt.min_inertial_number &&
              r.shear_rate > T(0);
  if (!r.flowing) {
    r.shear_stress = r.mu1 = r.mu2 = r.mu3 = nan;
    r.n1_over_tau = r.n0_over_tau = nan;
    r.planarity_d2 = r.planarity_d3 = r.vorticity_parameter = nan;
    return r;
  }

  const T g = r.shear_rate;
  const T g2 = g * g;
  const auto ddot = [](const mat3<T>& a, const mat3<T>& b) { return a.cwiseProduct(b).sum(); };

  r.shear_stress = -ddot(sigma, d) / (T(2) * g);
  r.dissipative = r.shear_stress > T(0);
  r.mu1 = r.shear_stress / p;
  const mat3<T> d2 = d * d;
  const mat3<T> d2_dev = d2 - (d2.trace() / T(3)) * mat3<T>::Identity();
  r.mu2 = T(3) / (T(2) * g2) * ddot(sigma, d2_dev) / p;
  r.mu3 = ddot(sigma, d * w - w * d) / (T(8) * g2 * p);
  r.n1_over_tau = T(4) * r.mu3 / r.mu1;
  r.n0_over_tau = -r.mu2 / r.mu1;

  const T d1 = r.d_axes.values(0);
  r.planarity_d2 = d1 > T(0) ? r.d_axes.values(1) / d1 : nan;
  r.planarity_d3 = d1 > T(0) ? r.d_axes.values(2) / d1 : nan;

  const vec3<T> e1 = r.d_axes.axes.col(0);
  const vec3<T> e3 = r.d_axes.axes.col(2);
  const mat3<T> gmat = e3 * e1.transpose() - e1 * e3.transpose();
  r.vorticity_parameter = std::abs(ddot(w, gmat) / ddot(gmat, gmat) / g);
  return r;
}

} // namespace gdem
