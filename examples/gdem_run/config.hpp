// gdem-run configuration: one INI file plus command-line overrides (--section.key=value).
//
// Every key has a unit, a default and an allowed range; unknown keys, out-of-range values,
// negative or non-integer counts and keys the chosen policies ignore are rejected with the key's
// name (gdem::parameter_error). Times are in the internal unit sqrt(m/kn)
// (docs/theory.md §1), rates in its inverse, stresses in kn/a, lengths in the mean diameter a.
#pragma once

#include <gdem/core/types.hpp>

#include "../common/option_errors.hpp"

#include <boost/program_options.hpp>

#include <filesystem>
#include <functional>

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
  std::string initial_state;          ///< LAMMPS data or gdem state file a new run starts from
  std::uint64_t checkpoint_every = 0; ///< steps between state_checkpoint.txt writes (0 = never)
  bool allow_overlap = false;         ///< run on when the largest overlap exceeds the bound
  bool summarise_only = false;        ///< rewrite run.output/summary.json from its thermo.csv
  std::uint64_t dump_every = 0;       ///< steps between dump.lammpstrj frames (0 = none)
  bool dump_contacts = false;         ///< a contacts.<step>.lammpstrj file per dump frame
  std::string config_file;
  std::vector<std::string> given; ///< keys set explicitly (INI file or command line)
  [[nodiscard]] bool was_given(const std::string& key) const {
    return std::find(given.begin(), given.end(), key) != given.end();
  }
};

/// One policy of a kind (contact law, ensemble, neighbour strategy) as the config sees it: its
/// name and the kind-specific keys it reads. Built from the driver's registry (registry.hpp).
struct policy_info {
  std::string name;
  std::vector<std::string> uses;
};
struct catalogue {
  std::vector<policy_info> laws, ensembles, strategies;
};

namespace detail {
inline std::string names(const std::vector<policy_info>& kind, const char* sep = " | ") {
  std::string out;
  for (const auto& p : kind)
    out += (out.empty() ? "" : sep) + p.name;
  return out;
}

} // namespace detail

/// The integer keys: parsed as text, so that "-10" or "1e3" is refused instead of wrapped.
struct integer_key {
  const char* key;
  std::uint64_t lo, hi;
  std::function<void(config&, std::uint64_t)> set;
  std::function<std::uint64_t(const config&)> get;
};
inline const std::vector<integer_key>& integer_keys() {
  constexpr std::uint64_t max = std::numeric_limits<std::uint64_t>::max();
  static const std::vector<integer_key> k{
      {"system.particles", 2, std::numeric_limits<std::uint32_t>::max(),
       [](config& c, std::uint64_t v) { c.particles = v; },
       [](const config& c) { return std::uint64_t(c.particles); }},
      {"system.seed", 0, max, [](config& c, std::uint64_t v) { c.seed = v; },
       [](const config& c) { return c.seed; }},
      {"run.steps", 1, max / 2, [](config& c, std::uint64_t v) { c.steps = v; },
       [](const config& c) { return c.steps; }},
      {"run.sample_every", 1, max / 2, [](config& c, std::uint64_t v) { c.sample_every = v; },
       [](const config& c) { return c.sample_every; }},
      {"run.preparation_max_steps", 1000, max / 2,
       [](config& c, std::uint64_t v) { c.preparation_max_steps = v; },
       [](const config& c) { return c.preparation_max_steps; }},
      {"run.threads", 1, 256, [](config& c, std::uint64_t v) { c.threads = unsigned(v); },
       [](const config& c) { return std::uint64_t(c.threads); }},
      {"run.sort_every", 0, max / 2, [](config& c, std::uint64_t v) { c.sort_every = v; },
       [](const config& c) { return std::uint64_t(c.sort_every); }},
      {"run.checkpoint_every", 0, max / 2,
       [](config& c, std::uint64_t v) { c.checkpoint_every = v; },
       [](const config& c) { return c.checkpoint_every; }},
      {"run.dump_every", 0, max / 2, [](config& c, std::uint64_t v) { c.dump_every = v; },
       [](const config& c) { return c.dump_every; }},
  };
  return k;
}

/// Digits only (no sign, exponent or fraction), within [lo, hi].
inline std::uint64_t parse_integer(const std::string& key, const std::string& text,
                                   std::uint64_t lo, std::uint64_t hi) {
  const auto bad = [&](const std::string& why) {
    throw gdem::parameter_error(key, "'" + text + "' " + why);
  };
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos)
    bad("is not a non-negative integer");
  if (text.size() > 20)
    bad("is too large");
  std::uint64_t v = 0;
  for (char ch : text) {
    const std::uint64_t d = std::uint64_t(ch - '0');
    if (v > (std::numeric_limits<std::uint64_t>::max() - d) / 10)
      bad("is too large");
    v = 10 * v + d;
  }
  if (v < lo || v > hi)
    bad("out of range; allowed [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

inline po::options_description describe(config& c, const catalogue& cat) {
  const std::string laws = detail::names(cat.laws), ensembles = detail::names(cat.ensembles),
                    strategies = detail::names(cat.strategies);
  po::options_description d("gdem-run options (INI sections [system], [contact], [ensemble], "
                            "[neighbour], [run]; on the command line --section.key=value)");
  // clang-format off
  d.add_options()
    ("help,h", "print this help and exit")
    ("config", po::value(&c.config_file), "INI configuration file (also accepted as the one positional argument)")
    ("system.particles", po::value<std::string>()->default_value(std::to_string(c.particles)),
     "number of spheres N [-], >= 2")
    ("system.seed", po::value<std::string>()->default_value(std::to_string(c.seed)), "random seed [-], a 64-bit unsigned integer")
    ("system.initial_volume_fraction", po::value(&c.initial_volume_fraction)->default_value(c.initial_volume_fraction),
     "volume fraction of the random dilute start [-], in (0, 0.35]")
    ("system.diameter_min", po::value(&c.diameter_min)->default_value(c.diameter_min),
     "smallest diameter [a], > 0")
    ("system.diameter_max", po::value(&c.diameter_max)->default_value(c.diameter_max),
     "largest diameter [a], >= diameter_min (diameters uniform in between)")
    ("system.density", po::value(&c.density)->default_value(c.density, "6/pi"),
     "material density [m/a^3], > 0 (6/pi: a sphere of diameter a has mass 1)")
    ("contact.law", po::value(&c.law)->default_value(c.law),
     laws.c_str())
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
     ensembles.c_str())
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
     strategies.c_str())
    ("neighbour.skin", po::value(&c.skin)->default_value(c.skin),
     "Verlet skin [a], in [0, 1] (the outer skin of nested_verlet_list)")
    ("neighbour.inner_skin", po::value(&c.inner_skin)->default_value(c.inner_skin),
     "inner-list skin [a], in [0, neighbour.skin] (nested_verlet_list only)")
    ("run.steps", po::value<std::string>()->default_value(std::to_string(c.steps)),
     "production steps after preparation [-], >= 1")
    ("run.sample_every", po::value<std::string>()->default_value(std::to_string(c.sample_every)),
     "steps between thermo.csv rows [-], >= 1")
    ("run.output", po::value(&c.output)->default_value(c.output), "output folder")
    ("run.overwrite", po::value(&c.overwrite)->default_value(c.overwrite),
     "replace the results of an earlier run in run.output")
    ("run.preparation", po::value(&c.preparation)->default_value(c.preparation),
     "compress_then_shear (tau = 0 until jammed, then tau on) | dilute (tau on from the start)")
    ("run.preparation_max_steps", po::value<std::string>()->default_value(std::to_string(c.preparation_max_steps)),
     "longest preparation [-], >= 1000")
    ("run.compression_rate", po::value(&c.compression_rate)->default_value(c.compression_rate),
     "isotropic compression rate -L_ii [1/time] to reach ensemble.volume_fraction, in (0, 0.1]")
    ("run.dt_over_tc", po::value(&c.dt_over_tc)->default_value(c.dt_over_tc),
     "time step in units of the collision time tc [-], in (0, 0.2]")
    ("run.threads", po::value<std::string>()->default_value(std::to_string(c.threads)),
     "OpenMP threads [-], in [1, 256]; results do not depend on the count while it is "
     "<= min(32, particles / 625) (see docs/gdem-run.md)")
    ("run.sort_every", po::value<std::string>()->default_value(std::to_string(c.sort_every)),
     "spatially sort particles every this many neighbour-list builds [-], 0 = never")
    ("run.max_inertial_number", po::value(&c.max_inertial_number)->default_value(c.max_inertial_number),
     "stop as runaway flow when the inertial number I exceeds this [-], > 0")
    ("run.min_volume_fraction", po::value(&c.min_volume_fraction)->default_value(c.min_volume_fraction),
     "stop as runaway dilation when phi falls below this after preparation [-], in [0, 0.5)")
    ("run.progress", po::value(&c.progress)->default_value(c.progress),
     "auto (live line on a TTY, plain lines otherwise) | plain | none")
    ("run.restart", po::value(&c.restart)->default_value(c.restart),
     "checkpoint file to continue from (state_final.txt, state_checkpoint.txt or "
     "state_last_good.txt of an earlier run): a preparation checkpoint finishes the preparation, "
     "a production one continues production up to run.steps production steps in total; "
     "particles and cell from the file, so system.particles, system.seed and "
     "system.initial_volume_fraction are unused (the other system.* keys set the units and must "
     "describe the file's particles). A file in run.output resumes that run in place")
    ("run.initial_state", po::value(&c.initial_state)->default_value(c.initial_state),
     "start a new run from this file's particles, cell and velocities instead of a random "
     "dilute packing: a LAMMPS data file (atom_style sphere) or a gdem state file "
     "(state_*.txt; its springs, cell momentum and phase are not used), told apart by content; "
     "system.particles, system.seed and system.initial_volume_fraction are then not read")
    ("run.checkpoint_every", po::value<std::string>()->default_value(std::to_string(c.checkpoint_every)),
     "write state_checkpoint.txt (the state at the first sample at or after each multiple of "
     "this many steps, in preparation and production) [-], 0 = never")
    ("run.dump_every", po::value<std::string>()->default_value(std::to_string(c.dump_every)),
     "append a frame to dump.lammpstrj (LAMMPS text dump: box, id type radius x y z vx vy vz "
     "fx fy fz omegax omegay omegaz) every this many steps [-], 0 = never")
    ("run.dump_contacts", po::value(&c.dump_contacts)->default_value(c.dump_contacts),
     "with each dump frame, write contacts.<step>.lammpstrj (LAMMPS dump local: id1 id2, branch "
     "vector, normal and tangential contact force); needs run.dump_every > 0")
    ("run.allow_overlap", po::value(&c.allow_overlap)->default_value(c.allow_overlap),
     "run on (with a warning in run.json) when the largest overlap at the start of production "
     "exceeds 5% of the mean diameter, instead of refusing")
    ("run.summarise_only", po::value(&c.summarise_only)->default_value(c.summarise_only),
     "run nothing: rewrite summary.json of the completed run in run.output from its thermo.csv "
     "with this build's statistics (pass the run's own config)");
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

/// Names and ranges of every key, and the keys that the chosen law, ensemble and strategy do not
/// read (an error naming the key, when it was given explicitly).
inline void validate(const config& c, const catalogue& cat) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  using detail::in_range;
  in_range("system.initial_volume_fraction", c.initial_volume_fraction, 0, 0.35, true, false);
  in_range("system.diameter_min", c.diameter_min, 0, inf, true, true, "[a]");
  in_range("system.diameter_max", c.diameter_max, c.diameter_min, inf, false, true, "[a]");
  in_range("system.density", c.density, 0, inf, true, true);
  in_range("contact.friction", c.friction, 0, inf, false, true);
  in_range("contact.kn", c.kn, 0, inf, true, true);
  in_range("contact.kt_over_kn", c.kt_over_kn, 0, inf, false, true);
  in_range("contact.gamma_n_tc", c.gamma_n_tc, 0, inf, false, true);
  in_range("contact.gamma_t_over_gamma_n", c.gamma_t_over_gamma_n, 0, inf, false, true);
  detail::one_of("contact.lever_arm", c.lever_arm, {"proportional", "radius"});
  in_range("ensemble.pressure", c.pressure, 0, inf, true, true, "[kn/a]");
  in_range("ensemble.shear_stress_ratio", c.shear_stress_ratio, 0, 5, false, false);
  in_range("ensemble.shear_rate", c.shear_rate, 0, 1, false, false, "[1/time]");
  in_range("ensemble.volume_fraction", c.volume_fraction, 0, 0.7, true, true);
  in_range("ensemble.cell_mass", c.cell_mass, 0, inf, false, true, "[m a^2]");
  in_range("ensemble.cell_frequency", c.cell_frequency, 0, inf, true, true);
  in_range("neighbour.skin", c.skin, 0, 1, false, false, "[a]");
  in_range("neighbour.inner_skin", c.inner_skin, 0, c.skin, false, false, "[a]");
  if (c.output.empty())
    throw gdem::parameter_error("run.output", "must name a folder");
  detail::one_of("run.preparation", c.preparation, {"compress_then_shear", "dilute"});
  in_range("run.compression_rate", c.compression_rate, 0, 0.1, true, false, "[1/time]");
  in_range("run.dt_over_tc", c.dt_over_tc, 0, 0.2, true, false);
  in_range("run.max_inertial_number", c.max_inertial_number, 0, inf, true, true);
  in_range("run.min_volume_fraction", c.min_volume_fraction, 0, 0.5, false, true);
  detail::one_of("run.progress", c.progress, {"auto", "plain", "none"});
  // The policy names, then the keys of each kind that the chosen policy does not read.
  const auto check_kind = [&](const char* kind_key, const std::string& chosen,
                              const std::vector<policy_info>& kind) {
    const policy_info* pick = nullptr;
    for (const auto& p : kind)
      if (p.name == chosen)
        pick = &p;
    if (pick == nullptr) {
      std::vector<std::string> allowed;
      for (const auto& p : kind)
        allowed.push_back(p.name);
      detail::one_of(kind_key, chosen, allowed);
    }
    for (const auto& p : kind)
      for (const auto& key : p.uses) {
        if (!c.was_given(key) ||
            std::find(pick->uses.begin(), pick->uses.end(), key) != pick->uses.end())
          continue;
        std::string readers;
        for (const auto& q : kind)
          if (std::find(q.uses.begin(), q.uses.end(), key) != q.uses.end() &&
              readers.find(q.name) == std::string::npos)
            readers += (readers.empty() ? "" : ", ") + q.name;
        throw gdem::parameter_error(key, std::string("is not read by ") + kind_key + " = " +
                                             chosen + " (read by " + readers + "); remove it");
      }
  };
  check_kind("contact.law", c.law, cat.laws);
  check_kind("ensemble.type", c.type, cat.ensembles);
  check_kind("neighbour.strategy", c.strategy, cat.strategies);
  if (c.dump_contacts && c.dump_every == 0)
    throw gdem::parameter_error("run.dump_contacts", "needs run.dump_every > 0");
  if (!c.initial_state.empty()) {
    if (!c.restart.empty())
      throw gdem::parameter_error("run.initial_state",
                                  "is not read with run.restart (a restart continues its file)");
    for (const char* key : {"system.particles", "system.seed", "system.initial_volume_fraction"})
      if (c.was_given(key))
        throw gdem::parameter_error(
            key, "is not read with run.initial_state (the file gives the particles); remove it");
  }
  if (c.type == "constant_volume" && c.restart.empty() && c.initial_state.empty() &&
      c.volume_fraction <= c.initial_volume_fraction)
    throw gdem::parameter_error("ensemble.volume_fraction",
                                "must exceed system.initial_volume_fraction (compression target)");
}

/// Parse the command line (and the config file: --config FILE or the one positional argument);
/// returns false if --help was printed.
inline bool parse(int argc, const char* const* argv, config& c, const catalogue& cat,
                  std::ostream& help_out) {
  auto desc = describe(c, cat);
  po::options_description all;
  all.add(desc).add_options()("positional", po::value<std::vector<std::string>>(), "");
  po::positional_options_description pos;
  pos.add("positional", -1);
  po::variables_map vm;
  auto rethrow = [](const po::error& e) -> void {
    // Name the key in our own format: "<key>: <what>".
    const std::string what = gdem_cli::message(e);
    if (const auto* u = dynamic_cast<const po::unknown_option*>(&e)) {
      std::string name = u->get_option_name();
      name = name.substr(std::min(name.size(), name.find_first_not_of('-')));
      name = name.substr(0, name.find('='));
      throw gdem::parameter_error(name, "unknown key (see gdem-run --help)");
    }
    const auto* named = dynamic_cast<const po::error_with_option_name*>(&e);
    std::string key = named ? named->get_option_name() : std::string();
    while (!key.empty() && key.front() == '-')
      key.erase(key.begin());
    throw gdem::parameter_error(key.empty() ? std::string("config") : key, what);
  };
  try {
    // Keys in full, as in the file: no abbreviation ("--run.st") stands for a key.
    constexpr int style =
        po::command_line_style::default_style & ~po::command_line_style::allow_guessing;
    po::store(po::command_line_parser(argc, argv).options(all).positional(pos).style(style).run(),
              vm);
    if (vm.count("help")) {
      help_out << "usage: gdem-run [FILE | --config FILE] [--section.key=value ...]\n\n"
               << desc << "\n";
      return false;
    }
    std::string file;
    if (vm.count("positional")) {
      const auto& p = vm["positional"].as<std::vector<std::string>>();
      if (p.size() > 1 || vm.count("config"))
        throw gdem::parameter_error("config", "one configuration file only (got '" + p.back() +
                                                  "' as well); other settings are "
                                                  "--section.key=value");
      file = p.front();
    } else if (vm.count("config")) {
      file = vm["config"].as<std::string>();
    }
    if (!file.empty()) {
      std::error_code ec;
      if (!std::filesystem::is_regular_file(file, ec))
        throw gdem::parameter_error("config", "'" + file + "' is not a readable file");
      std::ifstream in(file);
      if (!in)
        throw gdem::parameter_error("config", "cannot open file '" + file + "'");
      po::store(po::parse_config_file(in, desc, /*allow_unregistered=*/false), vm);
      c.config_file = file;
    }
    po::notify(vm);
  } catch (const gdem::parameter_error&) {
    throw;
  } catch (const po::error& e) {
    rethrow(e);
  }
  for (const auto& [key, value] : vm)
    if (!value.defaulted() && key != "positional" && key != "config")
      c.given.push_back(key);
  for (const auto& k : integer_keys())
    k.set(c, parse_integer(k.key, vm[k.key].as<std::string>(), k.lo, k.hi));
  validate(c, cat);
  return true;
}

} // namespace gdem_run
