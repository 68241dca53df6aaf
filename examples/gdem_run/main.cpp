// gdem-run — run one state point of the paper's study (or a variant) from an INI config.
//
//   gdem-run --config examples/03_stress_controlled_flow/stress_controlled.ini
//   gdem-run --config FILE --section.key=value ...   (command-line overrides)
//   gdem-run --help                                  (every key: unit, default, allowed range)
//
// Writes into run.output: thermo.csv (one row per sample), run.json (parameters, derived values,
// units, conventions, status), summary.json (steady means and errors), state_final.txt (and
// state_checkpoint.txt every run.checkpoint_every steps and on SIGINT/SIGTERM); run.restart
// continues from any of them. Exit status: 0 success; 1 bad configuration (nothing written);
// 2 any other error; 3 the run failed (diagnosis in run.json, last good state in
// state_last_good.txt); 130 / 143 stopped by SIGINT / SIGTERM (state_checkpoint.txt resumes it).
#include "registry.hpp"

#include <cstdio>
#include <iostream>

namespace gdem_run {

gdem::io::json parameters_json(const config& c) {
  gdem::io::json j = gdem::io::json::make_object();
  j["system.particles"] = c.particles;
  j["system.seed"] = c.seed;
  j["system.initial_volume_fraction"] = c.initial_volume_fraction;
  j["system.diameter_min"] = c.diameter_min;
  j["system.diameter_max"] = c.diameter_max;
  j["system.density"] = c.density;
  j["contact.law"] = c.law;
  j["contact.friction"] = c.friction;
  j["contact.kn"] = c.kn;
  j["contact.kt_over_kn"] = c.kt_over_kn;
  j["contact.gamma_n_tc"] = c.gamma_n_tc;
  j["contact.gamma_t_over_gamma_n"] = c.gamma_t_over_gamma_n;
  j["contact.lever_arm"] = c.lever_arm;
  j["ensemble.type"] = c.type;
  j["ensemble.pressure"] = c.pressure;
  j["ensemble.shear_stress_ratio"] = c.shear_stress_ratio;
  j["ensemble.shear_rate"] = c.shear_rate;
  j["ensemble.volume_fraction"] = c.volume_fraction;
  j["ensemble.cell_mass"] = c.cell_mass;
  j["ensemble.cell_frequency"] = c.cell_frequency;
  j["neighbour.strategy"] = c.strategy;
  j["neighbour.skin"] = c.skin;
  j["neighbour.inner_skin"] = c.inner_skin;
  j["run.steps"] = c.steps;
  j["run.sample_every"] = c.sample_every;
  j["run.output"] = c.output;
  j["run.preparation"] = c.preparation;
  j["run.preparation_max_steps"] = c.preparation_max_steps;
  j["run.compression_rate"] = c.compression_rate;
  j["run.dt_over_tc"] = c.dt_over_tc;
  j["run.threads"] = c.threads;
  j["run.sort_every"] = c.sort_every;
  j["run.max_inertial_number"] = c.max_inertial_number;
  j["run.min_volume_fraction"] = c.min_volume_fraction;
  j["run.restart"] = c.restart;
  j["run.initial_state"] = c.initial_state;
  j["run.checkpoint_every"] = c.checkpoint_every;
  j["run.allow_overlap"] = c.allow_overlap;
  j["run.dump_every"] = c.dump_every;
  j["run.dump_contacts"] = c.dump_contacts;
  return j;
}

/// Checks that need the built system (cutoff against the cell), done before anything is
/// written; the time step is checked against the law by start() (registry.hpp).
void validate_system(const config& c, const setup& su) {
  const T cutoff =
      2 * su.particles.max_radius() +
      (c.strategy == "verlet_list" || c.strategy == "nested_verlet_list" ? c.skin : 0.0);
  su.cell.check_cutoff(cutoff, "neighbour.cutoff");
}

/// The summary of the run's thermo.csv (steady window, means and errors) under this build.
gdem::io::json summarise(const config& c, const setup& su, const gdem::io::json& parameters) {
  gdem::run::summary_options so;
  so.diameter = su.mean_diameter;
  so.density = c.density;
  with_entry<ensemble_table>(c.type, [&](auto e) { so.watch = decltype(e)::steady; });
  return gdem::run::summarise_thermo((fs::path(c.output) / "thermo.csv").string(), parameters, so);
}

/// run.summarise_only: summary.json of a completed run rewritten from its thermo.csv; nothing
/// else is read or written.
int summarise_only(const config& c, const setup& su) {
  const fs::path dir(c.output);
  if (!fs::is_regular_file(dir / "state_final.txt") || !fs::is_regular_file(dir / "thermo.csv"))
    throw gdem::parameter_error("run.summarise_only",
                                "run.output '" + c.output +
                                    "' holds no completed run (state_final.txt and thermo.csv)");
  gdem::io::write_atomically((dir / "summary.json").string(),
                             summarise(c, su, parameters_json(c)).dump());
  std::fprintf(stdout, "gdem-run: summary.json of %s rewritten\n", c.output.c_str());
  return 0;
}

/// Bytes per particle of a run, measured as the peak resident size of gdem-run over N
/// (docs/gdem-run.md, "Memory"), with a margin.
constexpr double bytes_per_particle = 4096;

/// MemAvailable of /proc/meminfo in bytes (0 when unknown).
double available_memory() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  double kib = 0;
  std::string unit;
  while (in >> key >> kib >> unit)
    if (key == "MemAvailable:")
      return kib * 1024;
  return 0;
}

/// Refuse, before allocating, a run that does not fit into the machine's available memory.
void check_memory(const config& c) {
  if (!c.restart.empty() || !c.initial_state.empty())
    return; // the file's particles are read (and counted) first
  const double need = bytes_per_particle * double(c.particles);
  const double have = available_memory();
  if (have > 0 && need > have) {
    std::ostringstream os;
    os.precision(3);
    os << c.particles << " particles need about " << need / (1 << 30) << " GiB, more than the "
       << have / (1 << 30) << " GiB available";
    throw gdem::parameter_error("system.particles", os.str());
  }
}

} // namespace gdem_run

int main(int argc, char** argv) {
  using namespace gdem_run;
  install_signal_handlers();
  config cfg;
  setup su;
  const catalogue cat = make_catalogue();
  const auto config_error = [](const char* what) {
    std::cerr << "gdem-run: configuration error: " << what << "\n";
    return 1;
  };
  try {
    if (!parse(argc, argv, cfg, cat, std::cout))
      return 0;
    if (cfg.summarise_only)
      return summarise_only(cfg, make_setup(cfg));
    check_memory(cfg);
    su = make_setup(cfg);
    validate_system(cfg, su);
    check_output(cfg);
  } catch (const std::exception& e) {
    return config_error(e.what());
  }

  gdem::io::json meta = gdem::io::json::make_object();
  meta["program"] = "gdem-run";
  meta["gdem_version"] = gdem::version;
  meta["status"] = "running";
  meta["parameters"] = parameters_json(cfg);
  auto& d = meta["derived"];
  d["tc"] = su.cal.tc;
  d["dt"] = su.cal.dt;
  d["gamma_n"] = su.cal.gamma_n;
  d["gamma_t"] = su.cal.gamma_t;
  d["kt"] = su.cal.kt;
  d["e_n"] = su.cal.e_n;
  d["cell_mass_W_g"] = su.cell_mass;
  if (cfg.type == "constant_stress" || cfg.type == "per_component_stress")
    d["shear_stress_tau_ext"] = cfg.shear_stress_ratio * cfg.pressure;
  d["mean_diameter"] = su.mean_diameter;
  d["mean_particle_mass"] = su.mean_mass;
  d["initial_cell_side"] = su.cell.h()(0, 0);
  d["particles"] = su.particles.size(); // the restart file's count with run.restart
  auto& u = meta["units"];
  u["length"] = "mean diameter a";
  u["stiffness"] = "kn";
  u["mass"] = "m = mass of a sphere of diameter a";
  u["time"] = "sqrt(m/kn) (divide by derived.tc for units of tc)";
  u["rate"] = "sqrt(kn/m)";
  u["stress"] = "kn/a";
  u["cell_mass"] = "m a^2";
  auto& conv = meta["conventions"];
  conv["stress"] = "pressure-tensor convention: compressive positive, symmetrised; "
                   "sigma = (1/V)[sum r_ij (x) f_ij + sum m v' (x) v']";
  conv["velocity_gradient"] = "L_ij = dv_i/dx_j; simple shear has L_xy = dv_x/dy > 0";
  conv["shear_stress"] =
      "tau_ext tension positive: sigma_ext = p_ext I - tau_ext (e_x e_y + e_y e_x)";
  conv["gamma_dot"] = "|D| = sqrt(D:D/2) (half of dv_x/dy in simple shear)";
  conv["inertial_number"] = "I = gamma_dot a / sqrt(p/rho) with the paper's gamma_dot = |D|";
  conv["mu1"] = "tau/p with tau = -sigma:D/(2 gamma_dot)";
  conv["F"] =
      "continuous deformation gradient (flips excluded); production rows: since the start of "
      "production, preparation rows: since the dilute start";
  conv["thermo_phase"] = "0 = preparation, 1 = production";

  run_context ctx(cfg, su, meta);
  // Errors before the outputs are opened are configuration errors (nothing written); after,
  // every error is recorded in run.json.
  const auto failed = [&](const char* status, const std::string& why, int code) {
    std::cerr << "\ngdem-run: " << (code == 3 ? "run failed: " : "error: ") << why << "\n";
    try {
      if (code == 3)
        ctx.fail(why);
      else {
        meta["status"] = status;
        meta["diagnosis"] = why;
        ctx.write_meta();
      }
    } catch (const std::exception& e) {
      std::cerr << "gdem-run: cannot record the failure: " << e.what() << "\n";
    }
    return code;
  };
  try {
    run_law(ctx);
    ctx.thermo.close();
    gdem::io::write_checkpoint(ctx.out("state_final.txt").string(), ctx.good);
    gdem::io::write_atomically(ctx.out("summary.json").string(),
                               summarise(cfg, su, meta["parameters"]).dump());
    meta["status"] = "completed";
    ctx.write_meta();
  } catch (const interrupted& e) {
    std::cerr << "\ngdem-run: interrupted: " << e.what() << "; state in "
              << ctx.out("state_checkpoint.txt").string() << "\n";
    meta["status"] = "interrupted";
    meta["diagnosis"] = e.what();
    meta["resume_with"] = "--run.restart=" + ctx.out("state_checkpoint.txt").string();
    try {
      ctx.write_meta();
    } catch (const std::exception&) {
    }
    return 128 + e.signal;
  } catch (const gdem::simulation_error& e) {
    return ctx.opened ? failed("failed", e.what(), 3) : config_error(e.what());
  } catch (const run_failure& e) {
    return failed("failed", e.what(), 3);
  } catch (const std::exception& e) {
    if (!ctx.opened)
      return config_error(e.what());
    return failed("failed", e.what(), 2);
  } catch (...) {
    if (!ctx.opened)
      return config_error("unknown exception");
    return failed("failed", "unknown exception", 2);
  }
  std::fprintf(stdout, "gdem-run: completed %llu steps; results in %s\n",
               static_cast<unsigned long long>(ctx.global_step), cfg.output.c_str());
  return 0;
}
