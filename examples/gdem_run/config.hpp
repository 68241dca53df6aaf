// gdem-run configuration: one INI file plus command-line overrides (--section.key=value).
//
// Every key has a unit, a default and an allowed range; unknown keys and out-of-range values are
// rejected with the key's name (gdem::parameter_error). Times are in the internal unit sqrt(m/kn)
// (THEORY.md section 1), rates in its inverse, stresses in kn/a, lengths in the mean diameter a.
#pragma once

#include <gdem/core/types.hpp>

#include <boost/program_options.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

namespace gdem_run {

namespace po = boost::program_options;

struct config {
  // [system]
  std::size_t particles = 1000;
  std::uint64_t seed = 1;
  double initial_volume_fraction = 0.05;
  double diameter_min = 0.9, diameter_max = 1.1;
  double density = 6.0 / std::numbers::pi;
  // [contact]
  std::string law = "hooke";
  double friction = 0.3;
  double kn = 1.0, kt_over_kn = 1.0, gamma_n_tc = 0.5, gamma_t_over_gamma_n = 0.5;
  std::string lever_arm = "proportional";
  // [ensemble]
  std::string type = "constant_stress";
  double pressure = 1e-4;
  double shear_stress_ratio = 0.5;
  double shear_rate = 1e-3;
  double volume_fraction = 0.58;
  double cell_mass = 0.0;
  double cell_frequency = 2.2;
  // [neighbour]
  std::string strategy = "nested_verlet_list";
  double skin = 0.2;
  double inner_skin = 0.02;
  // [run]
  std::uint64_t steps = 200000;
  std::uint64_t sample_every = 100;
  std::string output = "gdem_out";
  std::string preparation = "compress_then_shear";
  std::uint64_t preparation_max_steps = 200000;
  double compression_rate = 1e-3;
  double dt_over_tc = 0.02;
  unsigned threads = 1;
  std::size_t sort_every = 8;
  double max_inertial_number = 3.0;
  double min_volume_fraction = 0.1;
  std::string progress = "auto";
  bool overwrite = false;
  std::string restart;                ///< checkpoint to continue from ("" = a new run)
  std::uint64_t checkpoint_every = 0; ///< steps between state_checkpoint.txt writes (0 = never)
  std::string config_file;
};

inline const std::vector<std::string> contact_laws{"hooke", "frictionless", "hertz_mindlin"};
inline const std::vector<std::string> ensemble_types{"constant_stress", "per_component_stress",
                                                     "constant_volume", "pressure_shear_rate",
                                                     "fixed_cell"};
inline const std::vector<std::string> neighbour_strategies{"nested_verlet_list", "verlet_list",
                                                           "linked_cells", "all_pairs"};

inline po::options_description describe(config& c) {
  po::options_description d("gdem-run options (INI sections [system], [contact], [ensemble], "
                            "[neighbour], [run]; on the command line --section.key=value)");
  // clang-format off
  d.add_options()
    ("help,h", "print this help and exit")
    ("config", po::value(&c.config_file), "INI configuration file")
    ("system.particles", po::value(&c.particles)->default_value(c.particles),
     "number of spheres N [-], >= 2")
    ("system.seed", po::value(&c.seed)->default_value(c.seed), "random seed [-]")
    ("system.initial_volume_fraction", po::value(&c.initial_volume_fraction)->default_value(c.initial_volume_fraction),
     "volume fraction of the random dilute start [-], in (0, 0.35]")
    ("system.diameter_min", po::value(&c.diameter_min)->default_value(c.diameter_min),
     "smallest diameter [a], > 0")
    ("system.diameter_max", po::value(&c.diameter_max)->default_value(c.diameter_max),
     "largest diameter [a], >= diameter_min (diameters uniform in between)")
    ("system.density", po::value(&c.density)->default_value(c.density, "6/pi"),
     "material density [m/a^3], > 0 (6/pi: a sphere of diameter a has mass 1)")
    ("contact.law", po::value(&c.law)->default_value(c.law),
     "hooke | frictionless | hertz_mindlin")
    ("contact.friction", po::value(&c.friction)->default_value(c.friction),
     "sliding friction coefficient mu_s [-], >= 0")
    ("contact.kn", po::value(&c.kn)->default_value(c.kn), "normal stiffness kn [force/length], > 0")
    ("contact.kt_over_kn", po::value(&c.kt_over_kn)->default_value(c.kt_over_kn),
     "tangential stiffness kt/kn [-], >= 0")
    ("contact.gamma_n_tc", po::value(&c.gamma_n_tc)->default_value(c.gamma_n_tc),
     "normal damping gamma_n tc [-], >= 0 (e_n = exp(-gamma_n tc / 2))")
    ("contact.gamma_t_over_gamma_n", po::value(&c.gamma_t_over_gamma_n)->default_value(c.gamma_t_over_gamma_n),
     "tangential damping gamma_t/gamma_n [-], >= 0")
    ("contact.lever_arm", po::value(&c.lever_arm)->default_value(c.lever_arm),
     "proportional (conserves angular momentum) | radius (LAMMPS)")
    ("ensemble.type", po::value(&c.type)->default_value(c.type),
     "constant_stress | per_component_stress | constant_volume | pressure_shear_rate | fixed_cell")
    ("ensemble.pressure", po::value(&c.pressure)->default_value(c.pressure),
     "applied pressure p_ext [kn/a], > 0 (stress-controlled ensembles)")
    ("ensemble.shear_stress_ratio", po::value(&c.shear_stress_ratio)->default_value(c.shear_stress_ratio),
     "applied tau_ext/p_ext [-], in [0, 5]; tau_ext > 0 drives dv_x/dy > 0")
    ("ensemble.shear_rate", po::value(&c.shear_rate)->default_value(c.shear_rate),
     "imposed dv_x/dy = L_xy [1/time] (constant_volume, pressure_shear_rate), in [0, 1]; "
     "as LAMMPS fix deform xy erate; the paper's gamma_dot = |D| is half of it")
    ("ensemble.volume_fraction", po::value(&c.volume_fraction)->default_value(c.volume_fraction),
     "volume fraction of constant_volume runs [-], in (0, 0.7); reached from the dilute start "
     "by isotropic compression at run.compression_rate")
    ("ensemble.cell_mass", po::value(&c.cell_mass)->default_value(c.cell_mass),
     "cell mass W_g [m a^2], >= 0; 0 = N kn a^2 / w_g^2")
    ("ensemble.cell_frequency", po::value(&c.cell_frequency)->default_value(c.cell_frequency),
     "w_g / sqrt(kn/m) [-], > 0, for the default cell mass")
    ("neighbour.strategy", po::value(&c.strategy)->default_value(c.strategy),
     "nested_verlet_list | verlet_list | linked_cells | all_pairs")
    ("neighbour.skin", po::value(&c.skin)->default_value(c.skin),
     "Verlet skin [a], in [0, 1] (the outer skin of nested_verlet_list)")
    ("neighbour.inner_skin", po::value(&c.inner_skin)->default_value(c.inner_skin),
     "inner-list skin [a], in [0, neighbour.skin] (nested_verlet_list only)")
    ("run.steps", po::value(&c.steps)->default_value(c.steps),
     "production steps after preparation [-], >= 1")
    ("run.sample_every", po::value(&c.sample_every)->default_value(c.sample_every),
     "steps between thermo.csv rows [-], >= 1")
    ("run.output", po::value(&c.output)->default_value(c.output), "output folder")
    ("run.overwrite", po::value(&c.overwrite)->default_value(c.overwrite),
     "replace the results of an earlier run in run.output")
    ("run.preparation", po::value(&c.preparation)->default_value(c.preparation),
     "compress_then_shear (tau = 0 until jammed, then tau on) | dilute (tau on from the start)")
    ("run.preparation_max_steps", po::value(&c.preparation_max_steps)->default_value(c.preparation_max_steps),
     "longest preparation [-], >= 1000")
    ("run.compression_rate", po::value(&c.compression_rate)->default_value(c.compression_rate),
     "isotropic compression rate -L_ii [1/time] to reach ensemble.volume_fraction, in (0, 0.1]")
    ("run.dt_over_tc", po::value(&c.dt_over_tc)->default_value(c.dt_over_tc),
     "time step in units of the collision time tc [-], in (0, 0.2]")
    ("run.threads", po::value(&c.threads)->default_value(c.threads),
     "OpenMP threads [-], in [1, 256]; results do not depend on the count while it is "
     "<= min(32, particles / 625) (see docs/gdem-run.md)")
    ("run.sort_every", po::value(&c.sort_every)->default_value(c.sort_every),
     "spatially sort particles every this many neighbour-list builds [-], 0 = never")
    ("run.max_inertial_number", po::value(&c.max_inertial_number)->default_value(c.max_inertial_number),
     "stop as runaway flow when the inertial number I exceeds this [-], > 0")
    ("run.min_volume_fraction", po::value(&c.min_volume_fraction)->default_value(c.min_volume_fraction),
     "stop as runaway dilation when phi falls below this after preparation [-], in [0, 0.5)")
    ("run.progress", po::value(&c.progress)->default_value(c.progress),
     "auto (live line on a TTY, plain lines otherwise) | plain | none")
    ("run.restart", po::value(&c.restart)->default_value(c.restart),
     "checkpoint file to continue from (state_final.txt, state_checkpoint.txt or "
     "state_last_good.txt of an earlier run): no preparation, run.steps of production with this "
     "config's law and ensemble; particles and cell from the file, so system.particles, "
     "system.seed and system.initial_volume_fraction are unused (the other system.* keys set "
     "the units and must describe the file's particles)")
    ("run.checkpoint_every", po::value(&c.checkpoint_every)->default_value(c.checkpoint_every),
     "write state_checkpoint.txt (the production state at the first sample at or after each "
     "multiple of this many steps) [-], 0 = never");
  // clang-format on
  return d;
}

namespace detail {
inline void one_of(const std::string& key, const std::string& v,
                   const std::vector<std::string>& allowed) {
  for (const auto& a : allowed)
    if (v == a)
      return;
  std::ostringstream os;
  os << "unknown value '" << v << "'; allowed:";
  for (const auto& a : allowed)
    os << " " << a;
  throw gdem::parameter_error(key, os.str());
}
inline void in_range(const std::string& key, double v, double lo, double hi, bool lo_open,
                     bool hi_open, const std::string& unit = "") {
  const bool ok = std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  if (!ok) {
    std::ostringstream os;
    os << "value " << v << " out of range; allowed " << (lo_open ? "(" : "[") << lo << ", ";
    if (hi == std::numeric_limits<double>::infinity())
      os << "inf)";
    else
      os << hi << (hi_open ? ")" : "]");
    if (!unit.empty())
      os << " " << unit;
    throw gdem::parameter_error(key, os.str());
  }
}
} // namespace detail

inline void validate(const config& c) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  using detail::in_range;
  if (c.particles < 2)
    throw gdem::parameter_error("system.particles", "need at least 2 particles");
  in_range("system.initial_volume_fraction", c.initial_volume_fraction, 0, 0.35, true, false);
  in_range("system.diameter_min", c.diameter_min, 0, inf, true, true, "[a]");
  in_range("system.diameter_max", c.diameter_max, c.diameter_min, inf, false, true, "[a]");
  in_range("system.density", c.density, 0, inf, true, true);
  detail::one_of("contact.law", c.law, contact_laws);
  in_range("contact.friction", c.friction, 0, inf, false, true);
  in_range("contact.kn", c.kn, 0, inf, true, true);
  in_range("contact.kt_over_kn", c.kt_over_kn, 0, inf, false, true);
  in_range("contact.gamma_n_tc", c.gamma_n_tc, 0, inf, false, true);
  in_range("contact.gamma_t_over_gamma_n", c.gamma_t_over_gamma_n, 0, inf, false, true);
  detail::one_of("contact.lever_arm", c.lever_arm, {"proportional", "radius"});
  detail::one_of("ensemble.type", c.type, ensemble_types);
  in_range("ensemble.pressure", c.pressure, 0, inf, true, true, "[kn/a]");
  in_range("ensemble.shear_stress_ratio", c.shear_stress_ratio, 0, 5, false, false);
  in_range("ensemble.shear_rate", c.shear_rate, 0, 1, false, false, "[1/time]");
  in_range("ensemble.volume_fraction", c.volume_fraction, 0, 0.7, true, true);
  in_range("ensemble.cell_mass", c.cell_mass, 0, inf, false, true, "[m a^2]");
  in_range("ensemble.cell_frequency", c.cell_frequency, 0, inf, true, true);
  detail::one_of("neighbour.strategy", c.strategy, neighbour_strategies);
  in_range("neighbour.skin", c.skin, 0, 1, false, false, "[a]");
  in_range("neighbour.inner_skin", c.inner_skin, 0, c.skin, false, false, "[a]");
  if (c.steps < 1)
    throw gdem::parameter_error("run.steps", "must be >= 1");
  if (c.sample_every < 1)
    throw gdem::parameter_error("run.sample_every", "must be >= 1");
  if (c.output.empty())
    throw gdem::parameter_error("run.output", "must name a folder");
  detail::one_of("run.preparation", c.preparation, {"compress_then_shear", "dilute"});
  if (c.preparation_max_steps < 1000)
    throw gdem::parameter_error("run.preparation_max_steps", "must be >= 1000");
  in_range("run.compression_rate", c.compression_rate, 0, 0.1, true, false, "[1/time]");
  in_range("run.dt_over_tc", c.dt_over_tc, 0, 0.2, true, false);
  if (c.threads < 1 || c.threads > 256)
    throw gdem::parameter_error("run.threads", "must be in [1, 256]");
  in_range("run.max_inertial_number", c.max_inertial_number, 0, inf, true, true);
  in_range("run.min_volume_fraction", c.min_volume_fraction, 0, 0.5, false, true);
  detail::one_of("run.progress", c.progress, {"auto", "plain", "none"});
  if (c.type == "constant_volume" && c.volume_fraction <= c.initial_volume_fraction)
    throw gdem::parameter_error("ensemble.volume_fraction",
                                "must exceed system.initial_volume_fraction (compression target)");
}

/// Parse the command line (and the --config file); returns false if --help was printed.
inline bool parse(int argc, const char* const* argv, config& c, std::ostream& help_out) {
  auto desc = describe(c);
  po::variables_map vm;
  auto rethrow = [](const po::error& e) -> void {
    // Name the key in our own format: "<key>: <what>".
    std::string what = e.what();
    std::string key;
    if (const auto* u = dynamic_cast<const po::unknown_option*>(&e)) {
      std::string name = u->get_option_name();
      name = name.substr(std::min(name.size(), name.find_first_not_of('-')));
      name = name.substr(0, name.find('='));
      throw gdem::parameter_error(name, "unknown key (see gdem-run --help)");
    }
    if (const auto* iv = dynamic_cast<const po::invalid_option_value*>(&e))
      key = iv->get_option_name();
    else if (const auto* ic = dynamic_cast<const po::invalid_config_file_syntax*>(&e))
      key = ic->get_option_name();
    while (!key.empty() && key.front() == '-')
      key.erase(key.begin());
    throw gdem::parameter_error(key.empty() ? std::string("config") : key, what);
  };
  try {
    po::store(po::command_line_parser(argc, argv).options(desc).run(), vm);
    if (vm.count("help")) {
      help_out << "usage: gdem-run [--config FILE] [--section.key=value ...]\n\n" << desc << "\n";
      return false;
    }
    if (vm.count("config")) {
      const std::string file = vm["config"].as<std::string>();
      std::ifstream in(file);
      if (!in)
        throw gdem::parameter_error("config", "cannot open file '" + file + "'");
      po::store(po::parse_config_file(in, desc, /*allow_unregistered=*/false), vm);
    }
    po::notify(vm);
  } catch (const gdem::parameter_error&) {
    throw;
  } catch (const po::error& e) {
    rethrow(e);
  }
  validate(c);
  return true;
}

} // namespace gdem_run
