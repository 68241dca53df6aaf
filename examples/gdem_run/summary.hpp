// gdem-run: summary.json — steady means and standard errors of the production samples.
#pragma once

#include "observe.hpp"

#include <gdem/io/json.hpp>

#include <cmath>
#include <functional>
#include <vector>

namespace gdem_run {

struct mean_error {
  double mean = 0, stderr_ = 0;
  bool plateau = false;
};

/// Mean and standard error by batch means (10 batches) — replaced by Flyvbjerg–Petersen blocking
/// where gdem/stats/blocking.hpp is available.
inline mean_error batch_means(const std::vector<double>& x) {
  mean_error r;
  if (x.empty())
    return r;
  double m = 0;
  for (double v : x)
    m += v;
  m /= double(x.size());
  r.mean = m;
  const std::size_t nb = 10;
  if (x.size() < 2 * nb)
    return r;
  const std::size_t len = x.size() / nb;
  double s2 = 0;
  for (std::size_t b = 0; b < nb; ++b) {
    double bm = 0;
    for (std::size_t k = b * len; k < (b + 1) * len; ++k)
      bm += x[k];
    bm /= double(len);
    s2 += (bm - m) * (bm - m);
  }
  r.stderr_ = std::sqrt(s2 / double(nb * (nb - 1)));
  return r;
}

inline gdem::io::json summarise(const std::vector<sample>& all, const gdem::io::json& parameters) {
  gdem::io::json out = gdem::io::json::make_object();
  out["parameters"] = parameters;
  // Steady window: the second half of production (see docs for the criterion).
  std::vector<sample> s(all.begin() + static_cast<long>(all.size() / 2), all.end());
  auto series = [&](const std::function<double(const sample&)>& f) {
    std::vector<double> x;
    x.reserve(s.size());
    for (const auto& v : s)
      x.push_back(f(v));
    return x;
  };
  auto put = [&](const char* name, const std::function<double(const sample&)>& f) {
    const mean_error me = batch_means(series(f));
    out["steady"][name]["mean"] = me.mean;
    out["steady"][name]["stderr"] = me.stderr_;
  };
  put("phi", [](const sample& v) { return v.phi; });
  put("p", [](const sample& v) { return v.p; });
  put("gamma_dot", [](const sample& v) { return v.gamma_dot; });
  put("I", [](const sample& v) { return v.inertial; });
  put("mu1", [](const sample& v) { return v.mu1; });
  put("sigma_xy", [](const sample& v) { return v.sigma(0, 1); });
  put("Z", [](const sample& v) { return v.z; });
  out["samples"] = s.size();
  // Flowing: F_xy grew by more than 0.1 over the steady window.
  const double dfxy = s.empty() ? 0.0 : s.back().f(0, 1) - s.front().f(0, 1);
  out["strain_in_window"] = dfxy;
  out["flowing"] = std::abs(dfxy) > 0.1;
  return out;
}

} // namespace gdem_run
