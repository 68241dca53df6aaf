// gdem-run — run one state point of the paper's study (or a variant) from an INI config.
//
//   gdem-run --config examples/03_stress_controlled_flow/stress_controlled.ini
//   gdem-run --config FILE --section.key=value ...   (command-line overrides)
//   gdem-run --help                                  (every key: unit, default, allowed range)
//
// Writes into run.output: thermo.csv (one row per sample), run.json (parameters, derived values,
// units, conventions, status), summary.json (steady means and errors), state_final.txt (and
// state_checkpoint.txt every run.checkpoint_every steps); run.restart continues from any of them.
// Exit status: 0 success; 1 bad configuration (nothing written); 3 the run failed (diagnosis in
// run.json, last good state in state_last_good.txt); 2 any other error.
#include "driver.hpp"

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
  j["run.checkpoint_every"] = c.checkpoint_every;
  return j;
}

void check_law_time_step(const config& c, const setup& su, T limit);

/// Checks that need the built system (time step against the fastest mode, cutoff against the
/// cell), done before anything is written.
void validate_system(const config& c, const setup& su) {
  const T cutoff =
      2 * su.particles.max_radius() +
      (c.strategy == "verlet_list" || c.strategy == "nested_verlet_list" ? c.skin : 0.0);
  su.cell.check_cutoff(cutoff, "neighbour.cutoff");
  const T limit = gdem::step_options<T>{}.max_dt_omega;
  try {
    check_law_time_step(c, su, limit);
  } catch (const gdem::parameter_error& e) {
    throw gdem::parameter_error("run.dt_over_tc", e.what());
  }
}

void check_law_time_step(const config& c, const setup& su, T limit) {
  if (c.law == "hooke")
    gdem::check_time_step(gdem::hooke<T>(gdem::to_hooke_params(su.cal)), su.particles, su.cal.dt,
                          limit);
  else if (c.law == "frictionless")
    gdem::check_time_step(gdem::frictionless<T>({su.cal.kn, su.cal.gamma_n}), su.particles,
                          su.cal.dt, limit);
  else {
    gdem::hertz_mindlin<T>::params p;
    p.kn = su.cal.kn;
    p.kt = su.cal.kt;
    gdem::check_time_step(gdem::hertz_mindlin<T>(p), su.particles, su.cal.dt, limit);
  }
}

} // namespace gdem_run

int main(int argc, char** argv) {
  using namespace gdem_run;
  config cfg;
  setup su;
  try {
    if (!parse(argc, argv, cfg, std::cout))
      return 0;
    su = make_setup(cfg);
    validate_system(cfg, su);
    check_output(cfg);
  } catch (const gdem::parameter_error& e) {
    std::cerr << "gdem-run: configuration error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "gdem-run: configuration error: " << e.what() << "\n";
    return 1;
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
  try {
    std::filesystem::create_directories(cfg.output);
    ctx.write_meta();
    ctx.thermo.open((fs::path(cfg.output) / "thermo.csv").string());
    if (!ctx.thermo)
      throw std::runtime_error("cannot write " + cfg.output + "/thermo.csv");
    write_header(ctx.thermo);
    if (cfg.law == "hooke")
      run_hooke(ctx);
    else if (cfg.law == "frictionless")
      run_frictionless(ctx);
    else
      run_hertz_mindlin(ctx);
  } catch (const gdem::simulation_error& e) {
    ctx.thermo.flush();
    std::cerr << "\ngdem-run: run failed: " << e.what() << "\n";
    ctx.fail(e.what());
    return 3;
  } catch (const run_failure& e) {
    ctx.thermo.flush();
    std::cerr << "\ngdem-run: run failed: " << e.what() << "\n";
    ctx.fail(e.what());
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "\ngdem-run: error: " << e.what() << "\n";
    meta["status"] = "error";
    meta["diagnosis"] = e.what();
    ctx.write_meta();
    return 2;
  }
  ctx.thermo.close();
  gdem::io::write_checkpoint((fs::path(cfg.output) / "state_final.txt").string(), ctx.good);
  summary_options so;
  so.diameter = su.mean_diameter;
  so.density = cfg.density;
  const gdem::io::json summary = summarise(ctx.production, meta["parameters"], so);
  std::ofstream((fs::path(cfg.output) / "summary.json").string()) << summary.dump();
  meta["status"] = "completed";
  ctx.write_meta();
  std::fprintf(stdout, "gdem-run: completed %llu steps; results in %s\n",
               static_cast<unsigned long long>(ctx.global_step), cfg.output.c_str());
  return 0;
}
