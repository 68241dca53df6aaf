// gdem-run: the run loop shared by every (contact law, ensemble, neighbour strategy) instantiation.
//
// Phases (THEORY.md section 4, "Preparation"):
//   stress ensembles  run.preparation = compress_then_shear: isotropic compression at p_ext with
//                     tau = 0 (and no imposed shear rate) until jammed, then the shear switched on;
//                     dilute: tau (or the shear rate) on from the dilute start (the paper).
//   constant_volume   isotropic compression at run.compression_rate from the dilute start to
//                     ensemble.volume_fraction, a short relaxation, then simple shear.
//   fixed_cell        NVE from the dilute start.
// Production runs run.steps steps; a thermo.csv row every run.sample_every steps. F is measured
// from the start of production. A run that fails (cell collapse, runaway flow, non-finite state)
// writes its last good state and a diagnosis, and exits with status 3.
#pragma once

#include "config.hpp"
#include "observe.hpp"
#include "progress.hpp"
#include "summary.hpp"

#include <gdem/gdem.hpp>
#include <gdem/io/checkpoint.hpp>
#include <gdem/io/json.hpp>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <optional>
#include <sstream>
#include <vector>

namespace gdem_run {

namespace fs = std::filesystem;
using T = double;

/// Raised for a run that cannot go on; the driver writes the last good state.
struct run_failure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Everything derived from the config before anything is written.
struct setup {
  gdem::particles<T> particles;
  gdem::triclinic_cell<T> cell;
  gdem::hooke_calibration<T> cal;
  T mean_diameter = 1;
  T mean_mass = 1; ///< mass of a sphere of the mean diameter
  T cell_mass = 0; ///< W_g
  /// run.restart: the checkpoint the run continues from (particles and cell are its own).
  std::optional<gdem::io::checkpoint<T>> restart;
};

/// The system.* keys that set the units (mean diameter and mass, hence dt, gamma and W_g) must
/// describe the restart file's particles: the earlier run's config is the one to pass.
inline void check_restart_particles(const config& c, const gdem::particles<T>& p) {
  const T tol = 1e-9;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const T d = 2 * p.radius[i];
    auto off = [&](const char* key, const std::string& what) {
      std::ostringstream os;
      os.precision(17);
      os << "particle " << p.id[i] << " of run.restart " << what
         << "; pass the system.* keys of the run that wrote the file (they set the units, dt "
            "and the cell mass)";
      throw gdem::parameter_error(key, os.str());
    };
    if (d < c.diameter_min * (1 - tol))
      off("system.diameter_min", "has diameter " + std::to_string(d) + " < system.diameter_min");
    if (d > c.diameter_max * (1 + tol))
      off("system.diameter_max", "has diameter " + std::to_string(d) + " > system.diameter_max");
    const T rho = p.mass[i] / (std::numbers::pi * d * d * d / 6);
    if (std::abs(rho / c.density - 1) > tol)
      off("system.density", "has density " + std::to_string(rho) + " != system.density");
  }
}

inline setup make_setup(const config& c) {
  setup s;
  s.mean_diameter = 0.5 * (c.diameter_min + c.diameter_max);
  s.mean_mass = c.density * std::numbers::pi * std::pow(s.mean_diameter, 3) / 6.0;
  s.cal = gdem::calibrate_hooke<T>(c.friction, c.kn, s.mean_mass, c.gamma_n_tc, c.kt_over_kn,
                                   c.gamma_t_over_gamma_n, c.dt_over_tc);
  if (!c.restart.empty()) {
    try {
      s.restart = gdem::io::read_checkpoint<T>(c.restart);
    } catch (const gdem::parameter_error& e) {
      throw gdem::parameter_error("run.restart", e.what());
    }
    s.particles = s.restart->p;
    s.cell = s.restart->cell;
    check_restart_particles(c, s.particles);
  } else {
    auto [p, cell] = gdem::random_packing<T>({.particles = c.particles,
                                              .volume_fraction = c.initial_volume_fraction,
                                              .seed = c.seed,
                                              .d_min = c.diameter_min,
                                              .d_max = c.diameter_max,
                                              .density = c.density});
    s.particles = std::move(p);
    s.cell = std::move(cell);
  }
  const T wg = c.cell_frequency * std::sqrt(c.kn / s.mean_mass);
  s.cell_mass = c.cell_mass > 0
                    ? c.cell_mass
                    : T(s.particles.size()) * c.kn * s.mean_diameter * s.mean_diameter / (wg * wg);
  return s;
}

/// Refuse to overwrite earlier results unless asked; create the folder.
inline void check_output(const config& c) {
  const fs::path out(c.output);
  if (fs::exists(out) && !fs::is_directory(out))
    throw gdem::parameter_error("run.output", "'" + c.output + "' exists and is not a folder");
  if (!c.overwrite && (fs::exists(out / "thermo.csv") || fs::exists(out / "run.json")))
    throw gdem::parameter_error("run.output", "'" + c.output +
                                                  "' holds results of an earlier run; choose "
                                                  "another folder or pass --run.overwrite=true");
}

/// State shared by the phases of one run.
struct run_context {
  const config& cfg;
  const setup& su;
  gdem::io::json& meta;
  progress prog;
  std::ofstream thermo;
  std::vector<sample> production;
  std::uint64_t global_step = 0;
  T time_offset = 0;
  // Last good state (particles, cell, cell momentum, springs), refreshed at every sample.
  gdem::io::checkpoint<T> good;
  bool good_in_production = false;
  std::uint64_t last_checkpoint = 0; ///< global step of the last state_checkpoint.txt

  run_context(const config& c, const setup& s, gdem::io::json& m)
      : cfg(c), su(s), meta(m), prog(c.progress) {}

  /// Integrator settings from the config: time step, threads, spatial sorting.
  [[nodiscard]] gdem::step_options<T> step_opts() const {
    gdem::step_options<T> o;
    o.dt = su.cal.dt;
    o.threads = cfg.threads;
    o.sort_every = cfg.sort_every;
    return o;
  }

  void write_meta() const {
    std::ofstream((fs::path(cfg.output) / "run.json").string()) << meta.dump();
  }

  /// Keep the state as the last good one; in production, also write state_checkpoint.txt at
  /// the first sample at or after each multiple of run.checkpoint_every (a restart runs
  /// production, so preparation states are not offered as checkpoints).
  template <class Sim>
  void remember(const Sim& sim, bool production = false) {
    good = gdem::io::make_checkpoint(sim, time_offset + sim.time(), global_step);
    good_in_production = production;
    const std::uint64_t every = cfg.checkpoint_every;
    if (production && every > 0 && global_step / every > last_checkpoint / every) {
      gdem::io::write_checkpoint((fs::path(cfg.output) / "state_checkpoint.txt").string(), good);
      last_checkpoint = global_step;
    }
  }

  /// run.restart: give `sim` (built from the checkpoint's particles and cell) its springs and
  /// cell momentum, and continue the step count and time from the checkpoint.
  template <class Sim>
  void resume(Sim& sim) {
    const auto& ck = *su.restart;
    const gdem::io::resumed r = gdem::io::resume(sim, ck);
    global_step = ck.step;
    last_checkpoint = ck.step;
    time_offset = ck.time;
    auto& m = meta["restart_result"];
    m["file"] = cfg.restart;
    m["step"] = ck.step;
    m["time"] = ck.time;
    m["contacts_in_file"] = ck.contacts.size();
    m["springs_restored"] = r.contacts;
    m["cell_momentum_in_file"] = ck.cell_momentum.has_value();
    m["cell_momentum_restored"] = r.cell_momentum;
    m["particles"] = ck.p.size();
    remember(sim, true);
  }

  template <class Sim>
  sample record(const Sim& sim, int phase, bool runaway_checks = false) {
    sample s = observe(sim, su.mean_diameter, cfg.density);
    if (phase == 1)
      observe_microstructure(sim, s);
    s.step = global_step;
    s.time += time_offset;
    s.phase = phase;
    write_row(thermo, s);
    if (!s.sigma.allFinite() || !std::isfinite(s.e_kin))
      throw run_failure("non-finite stress or kinetic energy at step " +
                        std::to_string(global_step));
    if (runaway_checks)
      check_runaway(s); // before remember(): the last good state stays the previous sample
    remember(sim, phase == 1);
    return s;
  }

  /// Runaway flow and dilation checks (stress-controlled production only).
  void check_runaway(const sample& s) const {
    if (s.inertial > cfg.max_inertial_number) {
      std::ostringstream os;
      os << "runaway flow at step " << s.step << ": inertial number I = " << s.inertial
         << " exceeds run.max_inertial_number = " << cfg.max_inertial_number
         << "; the applied shear stress ratio is probably above the largest the flow can carry "
            "(no steady state)";
      throw run_failure(os.str());
    }
    if (s.phi < cfg.min_volume_fraction) {
      std::ostringstream os;
      os << "runaway dilation at step " << s.step << ": phi = " << s.phi
         << " fell below run.min_volume_fraction = " << cfg.min_volume_fraction;
      throw run_failure(os.str());
    }
  }

  /// Write the last good state and the diagnosis.
  void fail(const std::string& diagnosis) {
    const fs::path out(cfg.output);
    gdem::io::write_checkpoint((out / "state_last_good.txt").string(), good);
    meta["status"] = "failed";
    meta["diagnosis"] = diagnosis;
    meta["last_good_state"] = "state_last_good.txt";
    meta["last_good_step"] = good.step;
    meta["last_good_phase"] = good_in_production ? "production" : "preparation";
    write_meta();
  }
};

/// Production loop, generic in the simulation type.
template <class Sim>
void produce(Sim& sim, run_context& ctx, bool stress_controlled) {
  const auto& c = ctx.cfg;
  sim.reset_deformation_reference();
  ctx.prog.begin("shear", c.steps);
  ctx.record(sim, 1);
  for (std::uint64_t k = 1; k <= c.steps; ++k) {
    sim.step();
    ++ctx.global_step;
    if (k % c.sample_every == 0 || k == c.steps) {
      const sample s = ctx.record(sim, 1, stress_controlled);
      ctx.production.push_back(s);
      ctx.prog.update(k, s.phi, s.inertial, s.mu1, k == c.steps);
    }
  }
  ctx.prog.end();
}

/// Jammed: over the last `window` samples, mean p within 5% of p_ext, phi drifting by less than
/// 2e-3 (relative) between the window's halves, and velocity fluctuations below 0.1 sqrt(p/rho).
inline bool jammed(const std::vector<sample>& s, std::size_t window, T p_ext, T density,
                   std::size_t n, T mean_mass) {
  if (s.size() < window)
    return false;
  const std::size_t a = s.size() - window, m = a + window / 2;
  T p = 0, phi1 = 0, phi2 = 0, ek = 0;
  for (std::size_t k = a; k < s.size(); ++k) {
    p += s[k].p;
    ek += s[k].e_kin;
    (k < m ? phi1 : phi2) += s[k].phi;
  }
  p /= T(window);
  ek /= T(window);
  phi1 /= T(m - a);
  phi2 /= T(s.size() - m);
  const T v_rms = std::sqrt(2 * ek / (T(n) * mean_mass));
  return std::abs(p / p_ext - 1) < 0.05 && std::abs(phi2 / phi1 - 1) < 2e-3 &&
         v_rms < 0.1 * std::sqrt(p_ext / density);
}

/// Stress-controlled ensembles (constant_stress, per_component_stress, pressure_shear_rate).
template <class Law, class Ensemble, class Neighbour>
void run_stress(run_context& ctx, const Law& law, const Neighbour& nb) {
  const auto& c = ctx.cfg;
  const bool imposed_rate = std::is_same_v<Ensemble, gdem::pressure_shear_rate<T>>;
  const T tau = imposed_rate ? T(0) : c.shear_stress_ratio * c.pressure;
  const bool compress_first = c.preparation == "compress_then_shear";
  gdem::stress_control<T> sc{c.pressure, compress_first ? T(0) : tau, ctx.su.cell_mass,
                             (imposed_rate && !compress_first) ? c.shear_rate : T(0)};
  if (ctx.su.restart) { // production only, with the applied stress (or rate) on
    sc.shear_stress = tau;
    sc.shear_rate = imposed_rate ? c.shear_rate : T(0);
    gdem::simulation sim(ctx.su.particles, ctx.su.cell, law, Ensemble(sc), nb, ctx.step_opts());
    ctx.resume(sim);
    produce(sim, ctx, true);
    return;
  }
  gdem::simulation sim(ctx.su.particles, ctx.su.cell, law, Ensemble(sc), nb, ctx.step_opts());
  ctx.remember(sim);
  if (compress_first) {
    ctx.prog.begin("compress", c.preparation_max_steps);
    std::vector<sample> prep;
    const std::size_t window = std::max<std::size_t>(20, 4000 / c.sample_every);
    bool done = false;
    std::uint64_t k = 0;
    while (k < c.preparation_max_steps && !done) {
      sim.step();
      ++ctx.global_step;
      ++k;
      if (k % c.sample_every == 0) {
        prep.push_back(ctx.record(sim, 0));
        done = jammed(prep, window, c.pressure, c.density, c.particles, ctx.su.mean_mass);
        ctx.prog.update(k, prep.back().phi, prep.back().inertial, prep.back().mu1, done);
      }
    }
    ctx.prog.end();
    ctx.meta["preparation_result"]["steps"] = k;
    ctx.meta["preparation_result"]["jammed"] = done;
    ctx.meta["preparation_result"]["phi"] = sim.solid_volume_fraction();
    ctx.meta["preparation_result"]["p"] = sim.pressure();
    if (!done)
      std::cerr << "gdem-run: warning: not jammed after run.preparation_max_steps = "
                << c.preparation_max_steps << " steps; switching the shear on anyway\n";
    if (imposed_rate)
      sim.ensemble().set_shear_rate(c.shear_rate);
    else
      sim.ensemble().set_applied(c.pressure, tau);
  }
  produce(sim, ctx, true);
}

/// constant_volume: compression at an imposed isotropic rate, relaxation, then simple shear.
template <class Law, class Neighbour>
void run_volume(run_context& ctx, const Law& law, const Neighbour& nb) {
  const auto& c = ctx.cfg;
  if (ctx.su.restart) { // simple shear of the checkpoint's cell at its volume
    gdem::simulation sim(ctx.su.particles, ctx.su.cell, law, gdem::constant_volume<T>(c.shear_rate),
                         nb, ctx.step_opts());
    ctx.resume(sim);
    produce(sim, ctx, false);
    return;
  }
  const T dt = ctx.su.cal.dt;
  const T phi0 = ctx.su.particles.total_solid_volume() / ctx.su.cell.volume();
  // phi(t) = phi0 exp(3 rate t): choose the step count, then the rate that lands exactly.
  const T target = c.volume_fraction;
  const auto n_comp = static_cast<std::uint64_t>(
      std::ceil(std::log(target / phi0) / (3 * c.compression_rate * dt)));
  const T rate = std::log(target / phi0) / (3 * T(n_comp) * dt);
  gdem::simulation prep(ctx.su.particles, ctx.su.cell, law,
                        gdem::imposed_rate<T>(-rate * gdem::mat3<T>::Identity()), nb,
                        ctx.step_opts());
  const std::uint64_t n_relax = 5000;
  ctx.prog.begin("compress", n_comp + n_relax);
  for (std::uint64_t k = 1; k <= n_comp + n_relax; ++k) {
    if (k == n_comp + 1)
      prep.ensemble().set_velocity_gradient(gdem::mat3<T>::Zero());
    prep.step();
    ++ctx.global_step;
    if (k % c.sample_every == 0) {
      const sample s = ctx.record(prep, 0);
      ctx.prog.update(k, s.phi, s.inertial, s.mu1);
    }
  }
  ctx.prog.end();
  ctx.meta["preparation_result"]["steps"] = n_comp + n_relax;
  ctx.meta["preparation_result"]["compression_rate"] = rate;
  ctx.meta["preparation_result"]["phi"] = prep.solid_volume_fraction();
  ctx.time_offset = prep.time();
  gdem::simulation sim(prep.state(), prep.cell(), law, gdem::constant_volume<T>(c.shear_rate), nb,
                       ctx.step_opts());
  produce(sim, ctx, false);
}

template <class Law, class Neighbour>
void run_fixed(run_context& ctx, const Law& law, const Neighbour& nb) {
  gdem::simulation sim(ctx.su.particles, ctx.su.cell, law, gdem::fixed_cell<T>{}, nb,
                       ctx.step_opts());
  if (ctx.su.restart)
    ctx.resume(sim);
  produce(sim, ctx, false);
}

/// Dispatch on the ensemble name (the neighbour strategy and law are already chosen).
template <class Law, class Neighbour>
void run_ensemble(run_context& ctx, const Law& law, const Neighbour& nb) {
  const std::string& e = ctx.cfg.type;
  if (e == "constant_stress")
    run_stress<Law, gdem::constant_stress<T>>(ctx, law, nb);
  else if (e == "per_component_stress")
    run_stress<Law, gdem::per_component_stress<T>>(ctx, law, nb);
  else if (e == "pressure_shear_rate")
    run_stress<Law, gdem::pressure_shear_rate<T>>(ctx, law, nb);
  else if (e == "constant_volume")
    run_volume(ctx, law, nb);
  else
    run_fixed(ctx, law, nb);
}

template <class Law>
void run_neighbour(run_context& ctx, const Law& law) {
  const std::string& s = ctx.cfg.strategy;
  if (s == "nested_verlet_list")
    run_ensemble(ctx, law, gdem::nested_verlet_list<T>(ctx.cfg.skin, ctx.cfg.inner_skin));
  else if (s == "verlet_list")
    run_ensemble(ctx, law, gdem::verlet_list<T>(ctx.cfg.skin));
  else if (s == "linked_cells")
    run_ensemble(ctx, law, gdem::linked_cells<T>{});
  else
    run_ensemble(ctx, law, gdem::all_pairs<T>{});
}

// One translation unit per contact law (dispatch_<law>.cpp) keeps compile times parallel.
void run_hooke(run_context& ctx);
void run_frictionless(run_context& ctx);
void run_hertz_mindlin(run_context& ctx);

} // namespace gdem_run
