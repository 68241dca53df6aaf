// gdem/run/summary.hpp — summary.json: the steady state of a run (docs/theory.md §§5 and 6).
//
// Steady window: gdem::steady_state_start on the series the ensemble leaves free (phi and the
// shear rate, the slope of current_frame_shear, under imposed stress; p and sigma_xy at fixed
// volume and rate; drift between the halves of the tail within two standard errors, with a blocking
// plateau, which needs halves of a few hundred correlation times of the slowest watched series); if
// no start passes, the second half of production is used and steady_state_found = false.
// Drift: steady.drift.<series> is gdem::test_drift on each watched series over that window
// (shear_rate: the interval rates of current_frame_shear); null means and errors when a half is
// too short.
// Scalar series (phi, p, Z2, Na0/Z2, ...): mean and Flyvbjerg–Petersen standard error
// (gdem::block_average; plateau_found says whether every such series reached a plateau).
// Rheology: from the window-averaged sigma and L (the time average of each sample interval's
// log(F_{i+1} F_i^-1), docs/theory.md §5), so mu_1, mu_2, mu_3, N1/tau, N0/tau are ratios of
// averages; their standard errors come from the spread of the same quantities over 16 contiguous
// sub-blocks. theta_c: the mean fabric against the window's D, its error from each sub-block's
// fabric and D. flowing: the window's engineering strain |Delta F_xy| exceeds 0.1 and I > 1e-5;
// otherwise the rate-based ratios are null and the stress-based ones are reported.
#pragma once

#include "gdem/io/json.hpp"
#include "gdem/measure/fabric.hpp"
#include "gdem/measure/rheology.hpp"
#include "gdem/run/thermo.hpp"
#include "gdem/stats/blocking.hpp"
#include "gdem/stats/steady_state.hpp"

#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace gdem::run {

struct summary_options {
  double diameter = 1, density = 6.0 / 3.141592653589793;
  std::size_t sub_blocks = 16;
  double min_strain = 0.1, min_inertial_number = 1e-5;
  steady_signals watch = stress_controlled_signals; ///< the ensemble's free series
};

/// Each sample interval's log(F_{i+1} F_i^-1) over [first, last): computed once, the summary
/// averages them over the window and over each of its sub-blocks.
template <class It>
inline std::vector<mat3<double>> interval_logs(It first, It last) {
  std::vector<mat3<double>> logs;
  for (It i = first; i != last && i + 1 != last; ++i)
    logs.emplace_back(mat3<double>((i + 1)->f * i->f.inverse()).log());
  return logs;
}

/// The mean L over the samples [first, last) from their interval logs, the first at `log`.
template <class It, class LogIt>
inline mat3<double> mean_velocity_gradient(It first, It last, LogIt log) {
  mat3<double> sum = mat3<double>::Zero();
  if (last - first < 2)
    return sum;
  for (It i = first; i + 1 != last; ++i, ++log)
    sum += *log;
  const double dt = (last - 1)->time - first->time;
  return dt > 0 ? mat3<double>(sum / dt) : mat3<double>::Zero();
}

/// The mean L over the samples [first, last): the time average of each interval's
/// log(F_{i+1} F_i^-1). Unlike log(F_last F_first^-1), it is not tilted by slow drifts of F's
/// other shears (F_yz wandering by 0.1 over 700 units of F_xy adds ~0.05 L_xy to L_xz).
template <class It>
inline mat3<double> window_velocity_gradient(It first, It last) {
  const auto logs = interval_logs(first, last);
  return mean_velocity_gradient(first, last, logs.begin());
}

/// The shear strain accumulated in the current configuration: g_0 = 0, g_{i+1} = g_i +
/// (F_{i+1} F_i^-1)_xy, whose slope is each interval's L_xy. The slope of F_xy itself also
/// carries F_xy times the relative change of F_yy: noise that grows with the strain.
inline std::vector<double> current_frame_shear(const std::vector<thermo_sample>& all) {
  std::vector<double> g;
  g.reserve(all.size());
  for (std::size_t i = 0; i < all.size(); ++i)
    g.push_back(i == 0 ? 0.0 : g.back() + (all[i].f * all[i - 1].f.inverse())(0, 1));
  return g;
}

namespace detail {

using sample_getter = std::function<double(const thermo_sample&)>;
using rheology_getter = std::function<double(const rheology<double>&)>;

/// The series the steady-state test may watch, from the samples (f_xy: current_frame_shear).
struct watched_series {
  std::vector<double> t, phi, fxy, p, sxy;
  explicit watched_series(const std::vector<thermo_sample>& all) : fxy(current_frame_shear(all)) {
    for (const auto& s : all) {
      t.push_back(s.time);
      phi.push_back(s.phi);
      p.push_back(s.p);
      sxy.push_back(s.sigma(0, 1));
    }
  }
  run_series<double> view() const { return {t, phi, fxy, p, sxy}; }
};

/// The first sample of the steady window, if the watched series certify one.
inline std::optional<std::size_t> steady_window_start(const std::vector<thermo_sample>& all,
                                                      const steady_signals& watch) {
  return steady_state_start(watched_series(all).view(), watch);
}

/// steady.<name> for the scalar series of the window; true when every one has a plateau.
inline bool put_scalar_series(io::json& out, const std::vector<thermo_sample>& w) {
  bool plateau = true;
  auto put = [&](const char* name, const sample_getter& f) {
    std::vector<double> x;
    x.reserve(w.size());
    for (const auto& s : w)
      x.push_back(f(s));
    const auto b = block_average(x);
    out["steady"][name]["mean"] = b.mean;
    out["steady"][name]["stderr"] = b.std_error;
    out["steady"][name]["plateau"] = b.plateau_found;
    plateau = plateau && b.plateau_found;
  };
  put("phi", [](const thermo_sample& s) { return s.phi; });
  put("p", [](const thermo_sample& s) { return s.p; });
  put("Z", [](const thermo_sample& s) { return s.z; });
  put("Z2", [](const thermo_sample& s) { return s.z2; });
  put("Na0_over_Z2", [](const thermo_sample& s) { return s.z2 > 0 ? s.na0 / s.z2 : 0.0; });
  put("sigma_xy", [](const thermo_sample& s) { return s.sigma(0, 1); });
  return plateau;
}

/// steady.drift.<name>: gdem::test_drift (default options) on each watched series of the window.
inline void put_drift(io::json& out, const std::vector<thermo_sample>& w,
                      const steady_signals& watch) {
  const steady_state_options opt;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const watched_series ws(w);
  auto put = [&](const char* name, const std::vector<double>& x) {
    const auto d = test_drift(x, opt);
    const bool judged = x.size() / 2 >= std::max<std::size_t>(opt.min_samples, 2);
    io::json& j = out["steady"]["drift"][name];
    j["mean_first"] = judged ? d.mean_first : nan;
    j["mean_second"] = judged ? d.mean_second : nan;
    j["drift"] = judged ? d.drift : nan;
    j["drift_error"] = judged ? d.drift_error : nan;
    j["plateau"] = d.plateau_second;
    j["steady"] = d.steady;
  };
  if (watch.phi)
    put("phi", ws.phi);
  if (watch.shear_rate)
    put("shear_rate", interval_rates(ws.t, ws.fxy));
  if (watch.pressure)
    put("p", ws.p);
  if (watch.shear_stress)
    put("sigma_xy", ws.sxy);
}

/// Mean of a matrix field over [first, last).
template <class It, class F>
mat3<double> mean_of(It first, It last, F get) {
  mat3<double> m = mat3<double>::Zero();
  std::size_t n = 0;
  for (auto it = first; it != last; ++it, ++n)
    m += get(*it);
  return mat3<double>(m / double(std::max<std::size_t>(n, 1)));
}

/// The `nb` contiguous sub-blocks of the window that compute_rheology accepts: the rheology of
/// each and theta_c [degrees] of its mean fabric against its D.
struct sub_block_stats {
  std::vector<rheology<double>> rheo;
  std::vector<double> theta_c;
};

inline sub_block_stats sub_block_rheology(const std::vector<thermo_sample>& w,
                                          const std::vector<mat3<double>>& logs, std::size_t nb,
                                          const rheology_options<double>& ro) {
  sub_block_stats blocks;
  for (std::size_t b = 0; b < nb; ++b) {
    const std::size_t i0 = b * w.size() / nb, i1 = (b + 1) * w.size() / nb;
    const auto a0 = w.begin() + static_cast<long>(i0);
    const auto a1 = w.begin() + static_cast<long>(i1);
    const mat3<double> sb = mean_of(a0, a1, [](const thermo_sample& s) { return s.sigma; });
    const mat3<double> fb = mean_of(a0, a1, [](const thermo_sample& s) { return s.fabric; });
    const mat3<double> lb = mean_velocity_gradient(a0, a1, logs.begin() + static_cast<long>(i0));
    try {
      const rheology<double> rb = compute_rheology(sb, lb, ro);
      const double theta = to_degrees(misalignment_angle<double>(fb, rb.strain_rate));
      blocks.rheo.push_back(rb);
      blocks.theta_c.push_back(theta);
    } catch (const parameter_error&) {
    }
  }
  return blocks;
}

/// Standard error of g's mean over the sub-blocks (NaN with fewer than two).
template <class T, class G>
double block_error(const std::vector<T>& blocks, const G& g) {
  if (blocks.size() < 2)
    return std::numeric_limits<double>::quiet_NaN();
  double m = 0, s2 = 0;
  for (const auto& x : blocks)
    m += g(x);
  m /= double(blocks.size());
  for (const auto& x : blocks)
    s2 += (g(x) - m) * (g(x) - m);
  return std::sqrt(s2 / double(blocks.size() - 1) / double(blocks.size()));
}

/// The rate-based ratios (null unless flowing) and the stress-based ones, with sub-block errors.
inline void put_ratios(io::json& out, const rheology<double>& r, bool flowing,
                       const std::vector<rheology<double>>& blocks) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::pair<const char*, rheology_getter>> rate_based{
      {"gamma_dot", [](const auto& x) { return x.shear_rate; }},
      {"I", [](const auto& x) { return x.inertial_number; }},
      {"mu1", [](const auto& x) { return x.mu1; }},
      {"mu2", [](const auto& x) { return x.mu2; }},
      {"mu3", [](const auto& x) { return x.mu3; }},
      {"N1_over_tau", [](const auto& x) { return x.n1_over_tau; }},
      {"N0_over_tau", [](const auto& x) { return x.n0_over_tau; }},
      {"beta", [](const auto& x) { return x.vorticity_parameter; }},
      {"d2_over_d1", [](const auto& x) { return x.planarity_d2; }},
      {"d3_over_d1", [](const auto& x) { return x.planarity_d3; }}};
  const std::vector<std::pair<const char*, rheology_getter>> stress_based{
      {"stress_shear_ratio", [](const auto& x) { return x.stress_shear_ratio; }},
      {"stress_n1_ratio", [](const auto& x) { return x.stress_n1_ratio; }},
      {"stress_n0_ratio", [](const auto& x) { return x.stress_n0_ratio; }}};
  for (const auto& [name, g] : rate_based) {
    out["steady"][name]["mean"] = flowing ? g(r) : nan;
    out["steady"][name]["stderr"] = flowing ? block_error(blocks, g) : nan;
  }
  for (const auto& [name, g] : stress_based) {
    out["steady"][name]["mean"] = g(r);
    out["steady"][name]["stderr"] = block_error(blocks, g);
  }
}

} // namespace detail

/// summary.json from a run's production samples (header comment); `parameters` is copied in.
inline io::json summarise(const std::vector<thermo_sample>& all, const io::json& parameters,
                          const summary_options& o) {
  using io::json;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  json out = json::make_object();
  out["parameters"] = parameters;
  if (all.size() < 4) {
    out["samples"] = all.size();
    out["flowing"] = nullptr;
    out["note"] = "too few production samples for a summary";
    return out;
  }
  const auto start = detail::steady_window_start(all, o.watch);
  const std::size_t k0 = start ? *start : all.size() / 2;
  const std::vector<thermo_sample> w(all.begin() + static_cast<long>(k0), all.end());
  out["steady_state_found"] = start.has_value();
  json watched = json::make_array();
  for (const auto& [on, name] : {std::pair{o.watch.phi, "phi"},
                                 {o.watch.shear_rate, "shear_rate"},
                                 {o.watch.pressure, "p"},
                                 {o.watch.shear_stress, "sigma_xy"}})
    if (on)
      watched.push_back(name);
  out["steady_state_watched"] = watched;
  out["steady_start_step"] = w.front().step;
  out["samples"] = w.size();
  const bool plateau = detail::put_scalar_series(out, w);
  detail::put_drift(out, w, o.watch);

  // Rheology from window averages, errors from sub-blocks.
  rheology_options<double> ro;
  ro.diameter = o.diameter;
  ro.density = o.density;
  ro.min_inertial_number = o.min_inertial_number;
  const auto sigma_of = [](const thermo_sample& s) { return s.sigma; };
  const auto fabric_of = [](const thermo_sample& s) { return s.fabric; };
  const mat3<double> sig = detail::mean_of(w.begin(), w.end(), sigma_of);
  const mat3<double> fab = detail::mean_of(w.begin(), w.end(), fabric_of);
  const auto logs = interval_logs(w.begin(), w.end());
  const mat3<double> l = mean_velocity_gradient(w.begin(), w.end(), logs.begin());
  const double strain = std::abs(w.back().f(0, 1) - w.front().f(0, 1));
  const auto r = compute_rheology(sig, l, ro);
  const bool flowing = r.flowing && strain > o.min_strain;
  out["flowing"] = flowing;
  out["strain_in_window"] = strain;
  out["plateau_found"] = plateau;
  const std::size_t nb = w.size() >= 2 * o.sub_blocks ? o.sub_blocks : 0;
  const auto blocks = detail::sub_block_rheology(w, logs, nb, ro);
  detail::put_ratios(out, r, flowing, blocks.rheo);
  // theta_c [degrees] from the mean fabric against the window's D, its error from the sub-blocks'.
  const double theta = flowing ? to_degrees(misalignment_angle<double>(fab, r.strain_rate)) : nan;
  out["steady"]["theta_c"]["mean"] = theta;
  out["steady"]["theta_c"]["stderr"] =
      flowing ? detail::block_error(blocks.theta_c, [](double x) { return x; }) : nan;
  out["window"]["t_start"] = w.front().time;
  out["window"]["t_end"] = w.back().time;
  out["window"]["dissipative"] = r.dissipative;
  return out;
}

/// summary.json of a thermo.csv file's production rows (at most 131072 kept, see
/// read_production_rows).
inline io::json summarise_thermo(const std::string& thermo_csv, const io::json& parameters,
                                 const summary_options& o) {
  return summarise(read_production_rows(thermo_csv), parameters, o);
}

} // namespace gdem::run
