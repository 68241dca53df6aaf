// gdem-calibrate — fit the rheological power laws of docs/theory.md §7 to many runs' summary.json
// files and print a Table-1 comparison with Srivastava et al. (2020).
//
// Input: summary.json files as written by gdem-run:
//   {"parameters": {"contact.friction": mu_s, ...},
//    "steady": {"phi": {"mean": .., "stderr": ..}, "I": {...}, "mu1": {...}, "mu2": {...},
//               "mu3": {...}, ...},
//    "flowing": true|false}
// Runs are grouped by mu_s (runs that differ only in system.seed, or in how long and how they ran,
// are realisations of one state point and are combined first); arrested runs (flowing = false) are
// listed but not fitted. Each law is fitted by weighted least squares with the runs' standard
// errors as sigma (gdem/fit/power_law.hpp); if any run of a group lacks a positive error, that law
// is fitted unweighted (errors then come from the scatter alone). --i-errors adds the errors of I
// by effective variance. Only A1..A4 are tabulated in the paper; they are strongly correlated with
// mu_i^0 and alpha_i, so read the comparison together with the fitted offsets and exponents.
#include <gdem/fit/power_law.hpp>
#include <gdem/stats/blocking.hpp>

#include "../common/option_errors.hpp"

#include <boost/program_options.hpp>
#include <boost/property_tree/json_parser.hpp>
#include <boost/property_tree/ptree.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace po = boost::program_options;
namespace pt = boost::property_tree;

namespace {

struct estimate {
  double mean = std::nan("");
  double stderr_ = std::nan("");
};

struct run_summary {
  std::string file;
  std::string point; ///< the state point: every parameter except the seed and the output folder
  std::size_t realisations = 1;
  double mu_s = 0;
  bool flowing = false;
  estimate phi, inertial, mu1, mu2, mu3;
};

std::optional<estimate> read_estimate(const pt::ptree& steady, const std::string& name) {
  const auto node = steady.get_child_optional(name);
  if (!node)
    return std::nullopt;
  estimate e;
  e.mean = node->get<double>("mean", std::nan(""));
  e.stderr_ = node->get<double>("stderr", std::nan(""));
  if (!std::isfinite(e.mean))
    return std::nullopt;
  return e;
}

/// Keys that choose a realisation or control the run, not the state point: seeds of one point
/// continued in place to different lengths are still realisations of it.
bool run_control(const std::string& key) {
  static const std::array<const char*, 8> keys = {
      "system.seed", "run.output",    "run.steps",    "run.checkpoint_every",
      "run.restart", "run.overwrite", "run.progress", "run.threads"};
  return std::find(keys.begin(), keys.end(), key) != keys.end();
}

std::optional<run_summary> read_summary(const std::string& file, const std::string& friction_key) {
  pt::ptree root;
  try {
    pt::read_json(file, root);
  } catch (const pt::json_parser_error& e) {
    std::cerr << "gdem-calibrate: skipping " << file << ": " << e.what() << "\n";
    return std::nullopt;
  }
  run_summary r;
  r.file = file;
  const auto params = root.get_child_optional("parameters");
  // parameter names contain dots ("contact.friction"): try the flat key (path separator '/'),
  // then the nested form {"contact": {"friction": ..}}
  std::optional<double> mu_s;
  if (params) {
    if (const auto flat = params->get_optional<double>(pt::ptree::path_type(friction_key, '/')))
      mu_s = *flat;
    else if (const auto nested = params->get_optional<double>(friction_key))
      mu_s = *nested;
  }
  if (!mu_s) {
    std::cerr << "gdem-calibrate: skipping " << file << ": no parameters/" << friction_key << "\n";
    return std::nullopt;
  }
  r.mu_s = *mu_s;
  for (const auto& [key, value] : *params)
    if (!run_control(key))
      r.point += key + "=" + value.data() + ";";
  r.flowing = root.get<bool>("flowing", false);
  const auto steady = root.get_child_optional("steady");
  if (!steady) {
    std::cerr << "gdem-calibrate: skipping " << file << ": no \"steady\" block\n";
    return std::nullopt;
  }
  const auto phi = read_estimate(*steady, "phi");
  const auto inertial = read_estimate(*steady, "I");
  const auto mu1 = read_estimate(*steady, "mu1");
  const auto mu2 = read_estimate(*steady, "mu2");
  const auto mu3 = read_estimate(*steady, "mu3");
  if (r.flowing && (!phi || !inertial || !mu1 || !mu2 || !mu3)) {
    std::cerr << "gdem-calibrate: skipping " << file
              << ": a flowing run needs steady phi, I, mu1, mu2, mu3\n";
    return std::nullopt;
  }
  if (r.flowing) {
    r.phi = *phi;
    r.inertial = *inertial;
    r.mu1 = *mu1;
    r.mu2 = *mu2;
    r.mu3 = *mu3;
  }
  return r;
}

/// Runs at the same state point (different seeds) are realisations of one point: their means are
/// combined (gdem::combine_realisations, docs/theory.md §6) before fitting.
std::vector<run_summary> combine_points(const std::vector<run_summary>& runs) {
  std::map<std::string, std::vector<run_summary>> by_point;
  for (const auto& r : runs)
    by_point[r.point + (r.flowing ? "flowing" : "arrested")].push_back(r);
  std::vector<run_summary> out;
  for (const auto& entry : by_point) {
    const std::vector<run_summary>& rs = entry.second; // not a binding: the lambda below uses it
    run_summary c = rs.front();
    c.realisations = rs.size();
    if (rs.size() > 1 && c.flowing) {
      auto merge = [&](estimate run_summary::*field) {
        std::vector<double> m, e;
        for (const auto& r : rs) {
          m.push_back((r.*field).mean);
          e.push_back((r.*field).stderr_);
        }
        const auto comb = gdem::combine_realisations(m, e);
        c.*field = {comb.mean, comb.std_error};
      };
      merge(&run_summary::phi);
      merge(&run_summary::inertial);
      merge(&run_summary::mu1);
      merge(&run_summary::mu2);
      merge(&run_summary::mu3);
    }
    out.push_back(c);
  }
  return out;
}

std::optional<gdem::power_law_fit<double>>
fit_group(gdem::rheology_law law, const std::vector<run_summary>& runs, bool use_i_errors) {
  std::vector<double> inertial, y, sy, si;
  bool weighted = true;
  bool i_weighted = use_i_errors;
  for (const auto& r : runs) {
    if (!r.flowing || !(r.inertial.mean > 0))
      continue;
    const estimate& e = law == gdem::rheology_law::mu1   ? r.mu1
                        : law == gdem::rheology_law::mu2 ? r.mu2
                        : law == gdem::rheology_law::mu3 ? r.mu3
                                                         : r.phi;
    inertial.push_back(r.inertial.mean);
    y.push_back(e.mean);
    sy.push_back(e.stderr_);
    si.push_back(r.inertial.stderr_);
    weighted = weighted && std::isfinite(e.stderr_) && e.stderr_ > 0;
    i_weighted = i_weighted && std::isfinite(r.inertial.stderr_) && r.inertial.stderr_ >= 0;
  }
  const std::size_t need = gdem::form_of(law).has_offset ? 4 : 3; // at least one dof
  if (inertial.size() < need)
    return std::nullopt;
  if (!weighted)
    sy.clear();
  if (!i_weighted || !weighted)
    si.clear();
  try {
    return gdem::fit_power_law<double>(law, inertial, y, sy, si);
  } catch (const gdem::parameter_error& e) {
    std::cerr << "gdem-calibrate: " << gdem::form_of(law).name << " fit failed: " << e.what()
              << "\n";
    return std::nullopt;
  }
}

std::string with_error(double v, double e) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f(%.3f)", v, e);
  return buf;
}

} // namespace

int main(int argc, char** argv) {
  std::vector<std::string> files;
  std::string friction_key = "contact.friction";
  bool use_i_errors = false;
  po::options_description desc("gdem-calibrate [options] summary.json...");
  desc.add_options()("help,h", "show this help")(
      "friction-key", po::value(&friction_key)->default_value(friction_key),
      "name of mu_s in the summaries' \"parameters\"")(
      "i-errors", po::bool_switch(&use_i_errors), "include the errors of I (effective variance)")(
      "files", po::value(&files)->composing(), "summary.json files");
  po::positional_options_description pos;
  pos.add("files", -1);
  po::variables_map vm;
  try {
    po::store(po::command_line_parser(argc, argv).options(desc).positional(pos).run(), vm);
    po::notify(vm);
  } catch (const po::error& e) {
    std::cerr << "gdem-calibrate: " << gdem_cli::message(e) << "\n" << desc << "\n";
    return 2;
  }
  if (vm.count("help") || files.empty()) {
    std::cout << desc << "\n";
    return files.empty() && !vm.count("help") ? 2 : 0;
  }

  std::map<double, std::vector<run_summary>> groups;
  for (const auto& f : files)
    if (auto r = read_summary(f, friction_key))
      groups[r->mu_s].push_back(*r);
  if (groups.empty()) {
    std::cerr << "gdem-calibrate: no usable summaries\n";
    return 1;
  }
  for (auto& [mu_s, runs] : groups) {
    const std::size_t n_files = runs.size();
    runs = combine_points(runs);
    if (runs.size() < n_files)
      std::printf("mu_s = %g: %zu summaries combined into %zu state points (realisations)\n", mu_s,
                  n_files, runs.size());
  }

  using gdem::rheology_law;
  const rheology_law laws[] = {rheology_law::mu1, rheology_law::mu2, rheology_law::mu3,
                               rheology_law::phi};

  std::printf("Table 1 comparison: fitted A_i (standard error) [Srivastava et al. 2020]\n");
  std::printf("%-7s %5s %5s  %-22s %-22s %-22s %-22s\n", "mu_s", "flow", "arr", "A1", "A2", "A3",
              "A4");
  std::map<double, std::array<std::optional<gdem::power_law_fit<double>>, 4>> fits;
  for (const auto& [mu_s, runs] : groups) {
    std::size_t flowing = 0;
    for (const auto& r : runs)
      flowing += r.flowing;
    const auto paper = gdem::srivastava2020_table1_lookup(mu_s, 1e-6);
    std::printf("%-7.4g %5zu %5zu ", mu_s, flowing, runs.size() - flowing);
    for (std::size_t k = 0; k < 4; ++k) {
      fits[mu_s][k] = fit_group(laws[k], runs, use_i_errors);
      const auto& f = fits[mu_s][k];
      std::string cell = f ? with_error(f->value.amplitude, f->std_error.amplitude) : "n/a";
      char ref[32] = "[--]";
      if (paper)
        std::snprintf(ref, sizeof ref, "[%.3f]", paper->amplitude(laws[k]));
      std::printf(" %-22s", (cell + " " + ref).c_str());
    }
    std::printf("\n");
  }

  std::printf("\nFull fits: offset, exponent, reduced chi^2 (points)\n");
  std::printf("%-7s  %-30s %-30s %-30s %-30s\n", "mu_s", "mu1: mu1_0 alpha1", "mu2: mu2_0 alpha2",
              "mu3: alpha3", "phi: phi0 alpha4");
  for (const auto& [mu_s, row] : fits) {
    std::printf("%-7.4g ", mu_s);
    for (std::size_t k = 0; k < 4; ++k) {
      const auto& f = row[k];
      std::string cell = "n/a";
      if (f) {
        char buf[96];
        if (gdem::form_of(laws[k]).has_offset)
          std::snprintf(buf, sizeof buf, "%s %s %.2f(%zu)",
                        with_error(f->value.offset, f->std_error.offset).c_str(),
                        with_error(f->value.exponent, f->std_error.exponent).c_str(),
                        f->reduced_chi2, f->n_points);
        else
          std::snprintf(buf, sizeof buf, "%s %.2f(%zu)",
                        with_error(f->value.exponent, f->std_error.exponent).c_str(),
                        f->reduced_chi2, f->n_points);
        cell = buf;
        if (!f->converged)
          cell += " !conv";
      }
      std::printf(" %-30s", cell.c_str());
    }
    std::printf("\n");
  }
  std::printf("\nPaper's quoted ranges (mu_s = 0 -> high friction): mu1_0 0.09 -> 0.33, alpha1 "
              "0.37 -> 0.70, mu2_0 0.01 -> 0.1, alpha2 0.28 -> 0.44, alpha3 0.85 -> 0.75, phi0 "
              "0.63 -> 0.59, alpha4 0.82 -> 0.92. I is the paper's (|D|-based) inertial number.\n");
  return 0;
}
