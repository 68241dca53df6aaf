// gdem/fit/power_law.hpp — weighted nonlinear least squares for the rheological power laws of
// docs/theory.md §7, with parameter standard errors, and the paper's Table 1.
//
// The four laws (I the paper's inertial number, gdem/measure/rheology.hpp):
//   mu1 = mu1_0 + A1 I^alpha1          mu2 = mu2_0 + A2 (I^2)^alpha2
//   mu3 = -A3 (I^2)^alpha3             phi = phi_0 - A4 I^alpha4
// all of the form y = offset + sign * amplitude * x^exponent with x = I or I^2 (offset fixed at 0
// for mu3). Parameters are (offset, amplitude, exponent) = (mu_i^0 or phi_0, A_i, alpha_i).
// Fit: minimise chi^2 = sum_i w_i (y_i - f(x_i; p))^2, w_i = 1/sigma_i^2 (w_i = 1 without errors),
// by Levenberg–Marquardt (Marquardt's diagonal scaling) started from the best point of a grid
// over the exponent, on which the model is linear in (offset, amplitude). Errors in I can be
// included by effective variance, sigma_i^2 <- sigma_y,i^2 + (df/dI)^2 sigma_I,i^2, re-weighted
// a few times at the current parameters (Orear 1982).
// Covariance: C = (J^T W J)^-1 at the minimum, scaled by the reduced chi^2 = chi^2/(n - n_p)
// (option; the brief's default); standard errors sqrt(diag C). The A's are strongly correlated with
// the other parameters (docs/theory.md §7): compare fitted curves, not single numbers.
// Table 1 of Srivastava et al. (2020): only A1..A4 are tabulated, by mu_s.
#pragma once

#include "gdem/core/types.hpp"

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <ranges>
#include <span>
#include <string>
#include <vector>

namespace gdem {

// ---- generic weighted least squares ------------------------------------------------------------

template <scalar T = double>
using dynamic_vector = Eigen::Matrix<T, Eigen::Dynamic, 1>;
template <scalar T = double>
using dynamic_matrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;

template <scalar T = double>
struct least_squares_options {
  std::size_t max_iterations = 500;
  T relative_tolerance = T(1e-12);   ///< stop when chi^2 and the step change less than this
  T initial_lambda = T(1e-3);        ///< Levenberg–Marquardt damping at the start
  bool scale_by_reduced_chi2 = true; ///< C = (J^T W J)^-1 chi^2/dof (else unscaled)
};

template <scalar T = double>
struct least_squares_result {
  dynamic_vector<T> parameters;
  dynamic_vector<T> std_errors;
  dynamic_matrix<T> covariance;
  T chi2 = 0;
  T reduced_chi2 = 0; ///< chi^2/dof, NaN for dof = 0
  std::size_t n_points = 0;
  std::size_t dof = 0;
  std::size_t iterations = 0;
  bool converged = false;
};

namespace detail {

/// The checks of weighted_least_squares' input, naming the argument at fault.
template <scalar T>
void check_fit_data(std::span<const T> x, std::span<const T> y, std::span<const T> sigma,
                    std::size_t np) {
  const std::size_t n = x.size();
  require(y.size() == n, "fit.y", "must have one value per x");
  require(sigma.empty() || sigma.size() == n, "fit.sigma", "must be empty or one per x");
  require(n >= np && np > 0, "fit", "needs at least as many points as parameters");
  for (std::size_t i = 0; i < n; ++i) {
    require(std::isfinite(x[i]) && std::isfinite(y[i]), "fit", "data must be finite");
    if (!sigma.empty())
      require(std::isfinite(sigma[i]) && sigma[i] > T(0), "fit.sigma",
              "errors must be finite and > 0");
  }
}

/// chi^2, reduced chi^2, the covariance (J^T J)^-1 (NaN when singular; scaled by the reduced
/// chi^2 if asked) and the standard errors of a finished fit.
template <scalar T>
void finish_fit(least_squares_result<T>& out, const dynamic_matrix<T>& jac, T chi2, bool scale) {
  const T nan = std::numeric_limits<T>::quiet_NaN();
  out.chi2 = chi2;
  out.reduced_chi2 = out.dof > 0 ? chi2 / T(out.dof) : nan;
  const dynamic_matrix<T> a = jac.transpose() * jac;
  Eigen::FullPivLU<dynamic_matrix<T>> lu(a);
  if (lu.isInvertible())
    out.covariance = lu.inverse();
  else
    out.covariance = dynamic_matrix<T>::Constant(a.rows(), a.cols(), nan);
  if (scale)
    out.covariance *= out.reduced_chi2;
  out.std_errors = out.covariance.diagonal().cwiseMax(T(0)).cwiseSqrt();
}

} // namespace detail

/// Weighted least squares of y(x) by Levenberg–Marquardt. `model(x, p, grad)` returns f(x; p) and
/// writes df/dp into grad (size p.size()). `sigma` empty: unit weights; otherwise one per point,
/// finite and > 0.
template <scalar T, class Model>
least_squares_result<T> weighted_least_squares(Model&& model, std::span<const T> x,
                                               std::span<const T> y, std::span<const T> sigma,
                                               dynamic_vector<T> p,
                                               const least_squares_options<T>& opt = {}) {
  const std::size_t n = x.size();
  const auto np = static_cast<std::size_t>(p.size());
  detail::check_fit_data(x, y, sigma, np);
  const auto ni = static_cast<Eigen::Index>(n);
  const auto npi = static_cast<Eigen::Index>(np);
  dynamic_vector<T> sw(ni); // sqrt of the weights
  for (Eigen::Index i = 0; i < ni; ++i)
    sw(i) = sigma.empty() ? T(1) : T(1) / sigma[static_cast<std::size_t>(i)];

  dynamic_matrix<T> jac = dynamic_matrix<T>::Zero(ni, npi);
  dynamic_vector<T> res = dynamic_vector<T>::Zero(ni);
  dynamic_vector<T> grad = dynamic_vector<T>::Zero(npi);
  // weighted residuals r = sqrt(w)(y - f) and Jacobian J = sqrt(w) df/dp at p
  auto linearise = [&](const dynamic_vector<T>& q, bool with_jacobian) {
    T chi2 = 0;
    for (Eigen::Index i = 0; i < ni; ++i) {
      const auto iu = static_cast<std::size_t>(i);
      const T f = model(x[iu], q, grad);
      res(i) = sw(i) * (y[iu] - f);
      if (with_jacobian)
        jac.row(i) = sw(i) * grad.transpose();
      chi2 += res(i) * res(i);
    }
    return chi2;
  };

  least_squares_result<T> out;
  out.n_points = n;
  out.dof = n - np;
  T chi2 = linearise(p, true);
  detail::require(std::isfinite(chi2), "fit", "model is not finite at the initial parameters");
  T lambda = opt.initial_lambda;
  for (std::size_t it = 0; it < opt.max_iterations; ++it) {
    out.iterations = it + 1;
    const dynamic_matrix<T> a = jac.transpose() * jac;
    const dynamic_vector<T> g = jac.transpose() * res;
    const T dmax = a.diagonal().maxCoeff();
    bool accepted = false;
    while (lambda < T(1e16)) {
      dynamic_matrix<T> am = a;
      for (Eigen::Index k = 0; k < npi; ++k)
        am(k, k) += lambda * std::max(a(k, k), dmax * T(1e-12) + std::numeric_limits<T>::min());
      const dynamic_vector<T> step = am.ldlt().solve(g);
      const dynamic_vector<T> trial = p + step;
      const T chi2_trial = linearise(trial, false);
      if (std::isfinite(chi2_trial) && chi2_trial <= chi2) {
        const T dchi = chi2 - chi2_trial;
        const T rel_step =
            (step.cwiseAbs().array() / (p.cwiseAbs().array() + std::numeric_limits<T>::epsilon()))
                .maxCoeff();
        p = trial;
        chi2 = linearise(p, true);
        lambda = std::max(lambda / T(10), T(1e-12));
        accepted = true;
        if (dchi <= opt.relative_tolerance * chi2 + std::numeric_limits<T>::min() &&
            rel_step <= std::sqrt(opt.relative_tolerance))
          out.converged = true;
        break;
      }
      lambda *= T(10);
    }
    // No step lowers chi^2 any more: at the minimum to round-off.
    if (!accepted) {
      linearise(p, true);
      out.converged = true;
    }
    if (out.converged || chi2 == T(0))
      break;
  }
  out.converged = out.converged || chi2 == T(0);
  out.parameters = p;
  detail::finish_fit(out, jac, chi2, opt.scale_by_reduced_chi2);
  return out;
}

// ---- the rheological power laws ----------------------------------------------------------------

enum class rheology_law { mu1, mu2, mu3, phi };

/// y = offset + sign * amplitude * x^exponent with x = I or I^2.
struct power_law_form {
  bool squared_argument; ///< x = I^2
  int sign;              ///< +1 or -1
  bool has_offset;       ///< false: offset fixed at 0
  const char* name;
};

[[nodiscard]] constexpr power_law_form form_of(rheology_law law) noexcept {
  switch (law) {
  case rheology_law::mu1:
    return {false, +1, true, "mu1"};
  case rheology_law::mu2:
    return {true, +1, true, "mu2"};
  case rheology_law::mu3:
    return {true, -1, false, "mu3"};
  case rheology_law::phi:
    break;
  }
  return {false, -1, true, "phi"};
}

template <scalar T = double>
struct power_law_parameters {
  T offset = 0;    ///< mu_i^0 or phi_0 (0 for mu3)
  T amplitude = 0; ///< A_i
  T exponent = 1;  ///< alpha_i
};

/// The law at inertial number I > 0.
template <scalar T>
[[nodiscard]] T evaluate_law(rheology_law law, const power_law_parameters<T>& p, T inertial) {
  const power_law_form f = form_of(law);
  const T x = f.squared_argument ? inertial * inertial : inertial;
  return p.offset + T(f.sign) * p.amplitude * std::pow(x, p.exponent);
}

template <scalar T = double>
struct power_law_fit {
  rheology_law law = rheology_law::mu1;
  power_law_parameters<T> value{};
  power_law_parameters<T> std_error{}; ///< offset error 0 when the offset is fixed (mu3)
  Eigen::Matrix<T, 3, 3> covariance = Eigen::Matrix<T, 3, 3>::Zero(); ///< (offset, A, alpha)
  T chi2 = 0;
  T reduced_chi2 = 0;
  std::size_t n_points = 0;
  std::size_t dof = 0;
  std::size_t iterations = 0;
  bool converged = false;
};

template <scalar T = double>
struct power_law_fit_options {
  least_squares_options<T> least_squares{};
  T exponent_min = T(0.02); ///< grid for the starting exponent
  T exponent_max = T(3);
  std::size_t exponent_steps = 150;
  std::size_t reweightings = 5; ///< effective-variance passes when I errors are given
};

namespace detail {
/// Best (offset, amplitude) for a fixed exponent by weighted linear least squares; returns chi^2.
template <scalar T>
T linear_power_law(const power_law_form& f, std::span<const T> x, std::span<const T> y,
                   std::span<const T> w, T alpha, T& offset, T& amplitude) {
  T s00 = 0, s01 = 0, s11 = 0, b0 = 0, b1 = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const T g = T(f.sign) * std::pow(x[i], alpha);
    s00 += w[i];
    s01 += w[i] * g;
    s11 += w[i] * g * g;
    b0 += w[i] * y[i];
    b1 += w[i] * g * y[i];
  }
  if (f.has_offset) {
    const T det = s00 * s11 - s01 * s01;
    if (!(std::abs(det) > T(0)))
      return std::numeric_limits<T>::infinity();
    offset = (s11 * b0 - s01 * b1) / det;
    amplitude = (s00 * b1 - s01 * b0) / det;
  } else {
    if (!(s11 > T(0)))
      return std::numeric_limits<T>::infinity();
    offset = 0;
    amplitude = b1 / s11;
  }
  T chi2 = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const T r = y[i] - offset - amplitude * T(f.sign) * std::pow(x[i], alpha);
    chi2 += w[i] * r * r;
  }
  return chi2;
}

/// The starting point of a power-law fit: the best exponent on the options' grid, with (offset,
/// amplitude) solved linearly for each.
template <scalar T>
power_law_parameters<T> grid_start(const power_law_form& f, std::span<const T> x,
                                   std::span<const T> y, std::span<const T> w,
                                   const power_law_fit_options<T>& opt) {
  T best = std::numeric_limits<T>::infinity();
  power_law_parameters<T> start{};
  for (std::size_t k = 0; k <= opt.exponent_steps; ++k) {
    const T alpha = opt.exponent_min + (opt.exponent_max - opt.exponent_min) * T(k) /
                                           T(std::max<std::size_t>(opt.exponent_steps, 1));
    T c = 0, a = 0;
    const T chi2 = linear_power_law<T>(f, x, y, w, alpha, c, a);
    if (chi2 < best) {
      best = chi2;
      start = {c, a, alpha};
    }
  }
  return start;
}

/// A least-squares result over (offset, amplitude, exponent) or (amplitude, exponent) as a
/// power_law_fit over (offset, A, alpha).
template <scalar T>
power_law_fit<T> to_power_law_fit(rheology_law law, const power_law_form& f,
                                  const least_squares_result<T>& r) {
  power_law_fit<T> out;
  out.law = law;
  const Eigen::Index o = f.has_offset ? 1 : 0;
  out.value = {f.has_offset ? r.parameters(0) : T(0), r.parameters(o), r.parameters(o + 1)};
  out.std_error = {f.has_offset ? r.std_errors(0) : T(0), r.std_errors(o), r.std_errors(o + 1)};
  const Eigen::Index shift = f.has_offset ? 0 : 1;
  for (Eigen::Index a = 0; a < r.covariance.rows(); ++a)
    for (Eigen::Index b = 0; b < r.covariance.cols(); ++b)
      out.covariance(a + shift, b + shift) = r.covariance(a, b);
  out.chi2 = r.chi2;
  out.reduced_chi2 = r.reduced_chi2;
  out.n_points = r.n_points;
  out.dof = r.dof;
  out.iterations = r.iterations;
  out.converged = r.converged;
  return out;
}
} // namespace detail

/// Fit one law to points (I_i, y_i) with errors sigma_y (empty: unweighted) and optionally errors
/// of I (empty: none). Every I_i must be > 0 (arrested runs have no place in these fits).
template <scalar T>
power_law_fit<T> fit_power_law(rheology_law law, std::span<const T> inertial, std::span<const T> y,
                               std::span<const T> sigma_y = {},
                               std::span<const T> sigma_inertial = {},
                               const power_law_fit_options<T>& opt = {}) {
  const power_law_form f = form_of(law);
  const std::size_t n = inertial.size();
  detail::require(y.size() == n, "fit.y", "must have one value per I");
  detail::require(sigma_y.empty() || sigma_y.size() == n, "fit.sigma", "one per point or none");
  detail::require(sigma_inertial.empty() || sigma_inertial.size() == n, "fit.sigma_I",
                  "one per point or none");
  const std::size_t np = f.has_offset ? 3 : 2;
  detail::require(n >= np, "fit",
                  std::string("a ") + f.name + " fit needs at least " + std::to_string(np) +
                      " points");
  std::vector<T> x(n), w(n), sig(sigma_y.begin(), sigma_y.end());
  for (std::size_t i = 0; i < n; ++i) {
    detail::require(std::isfinite(inertial[i]) && inertial[i] > T(0), "fit.I",
                    "inertial numbers must be finite and > 0");
    x[i] = f.squared_argument ? inertial[i] * inertial[i] : inertial[i];
    w[i] = sigma_y.empty() ? T(1) : T(1) / (sigma_y[i] * sigma_y[i]);
  }

  const power_law_parameters<T> start = detail::grid_start<T>(f, x, y, w, opt);

  // Parameter vector: (offset, amplitude, exponent) or (amplitude, exponent).
  auto model = [&f](T xi, const dynamic_vector<T>& p, dynamic_vector<T>& grad) {
    const Eigen::Index o = f.has_offset ? 1 : 0;
    const T amp = p(o), alpha = p(o + 1);
    const T xa = std::pow(xi, alpha);
    const T s = T(f.sign);
    if (f.has_offset)
      grad(0) = T(1);
    grad(o) = s * xa;
    grad(o + 1) = s * amp * xa * std::log(xi);
    return (f.has_offset ? p(0) : T(0)) + s * amp * xa;
  };
  auto pack = [&](const power_law_parameters<T>& q) {
    dynamic_vector<T> p(static_cast<Eigen::Index>(np));
    if (f.has_offset)
      p << q.offset, q.amplitude, q.exponent;
    else
      p << q.amplitude, q.exponent;
    return p;
  };

  least_squares_result<T> r = weighted_least_squares<T>(
      model, std::span<const T>(x), y, std::span<const T>(sig), pack(start), opt.least_squares);
  if (!sigma_inertial.empty()) {
    std::vector<T> sig_eff(n);
    for (std::size_t pass = 0; pass < opt.reweightings; ++pass) {
      const T amp = r.parameters(f.has_offset ? 1 : 0);
      const T alpha = r.parameters(f.has_offset ? 2 : 1);
      for (std::size_t i = 0; i < n; ++i) {
        // df/dI = sign A alpha x^(alpha-1) dx/dI, dx/dI = 1 or 2I
        const T dxdi = f.squared_argument ? T(2) * inertial[i] : T(1);
        const T dfdi = T(f.sign) * amp * alpha * std::pow(x[i], alpha - T(1)) * dxdi;
        const T sy = sigma_y.empty() ? T(0) : sigma_y[i];
        sig_eff[i] = std::sqrt(sy * sy + dfdi * dfdi * sigma_inertial[i] * sigma_inertial[i]);
        if (!(sig_eff[i] > T(0)))
          sig_eff[i] = std::numeric_limits<T>::min();
      }
      const dynamic_vector<T> before = r.parameters;
      r = weighted_least_squares<T>(model, std::span<const T>(x), y, std::span<const T>(sig_eff),
                                    r.parameters, opt.least_squares);
      const T change = ((r.parameters - before).cwiseAbs().array() /
                        (before.cwiseAbs().array() + std::numeric_limits<T>::epsilon()))
                           .maxCoeff();
      if (change < T(1e-8))
        break;
    }
  }

  return detail::to_power_law_fit<T>(law, f, r);
}

/// Convenience overload for contiguous ranges (std::vector, std::array, ...).
template <class R1, class R2>
requires std::ranges::contiguous_range<R1> && std::ranges::contiguous_range<R2> &&
    scalar<std::ranges::range_value_t<R1>> &&
    std::same_as<std::ranges::range_value_t<R1>, std::ranges::range_value_t<R2>>
auto fit_power_law(rheology_law law, const R1& inertial, const R2& y) {
  using T = std::ranges::range_value_t<R1>;
  return fit_power_law<T>(
      law, std::span<const T>(std::ranges::data(inertial), std::ranges::size(inertial)),
      std::span<const T>(std::ranges::data(y), std::ranges::size(y)));
}

// ---- Table 1 of Srivastava, Silbert, Grest & Lechman (2020), docs/theory.md §7 ---------------

struct table1_row {
  double mu_s; ///< sliding friction coefficient
  double a1, a2, a3, a4;
  [[nodiscard]] constexpr double amplitude(rheology_law law) const noexcept {
    switch (law) {
    case rheology_law::mu1:
      return a1;
    case rheology_law::mu2:
      return a2;
    case rheology_law::mu3:
      return a3;
    case rheology_law::phi:
      break;
    }
    return a4;
  }
};

inline constexpr std::array<table1_row, 14> srivastava2020_table1{{
    {0.0, 0.530, 0.240, 0.098, 0.272},
    {0.001, 0.530, 0.243, 0.098, 0.274},
    {0.003, 0.528, 0.247, 0.102, 0.276},
    {0.01, 0.522, 0.252, 0.107, 0.274},
    {0.03, 0.516, 0.270, 0.113, 0.263},
    {0.04, 0.516, 0.274, 0.116, 0.259},
    {0.05, 0.520, 0.284, 0.118, 0.254},
    {0.06, 0.518, 0.290, 0.128, 0.251},
    {0.08, 0.531, 0.322, 0.127, 0.247},
    {0.1, 0.526, 0.303, 0.141, 0.246},
    {0.14, 0.545, 0.330, 0.140, 0.243},
    {0.18, 0.554, 0.360, 0.153, 0.241},
    {0.23, 0.562, 0.366, 0.151, 0.238},
    {0.3, 0.573, 0.398, 0.151, 0.230},
}};

/// The Table 1 row for this mu_s (within `tolerance`), or nullopt: the paper has no row for it.
[[nodiscard]] inline std::optional<table1_row>
srivastava2020_table1_lookup(double mu_s, double tolerance = 1e-9) {
  for (const auto& row : srivastava2020_table1)
    if (std::abs(row.mu_s - mu_s) <= tolerance)
      return row;
  return std::nullopt;
}

} // namespace gdem
