// gdem-run: the run loop shared by every (contact law, ensemble, neighbour strategy) instantiation.
//
// Phases (docs/theory.md §4, "Preparation"):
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
#include "progress.hpp"

#include <gdem/gdem.hpp>
#include <gdem/io/checkpoint.hpp>
#include <gdem/io/files.hpp>
#include <gdem/io/json.hpp>
#include <gdem/io/lammps_data.hpp>
#include <gdem/io/lammps_dump.hpp>
#include <gdem/run/protocol.hpp>
#include <gdem/run/summary.hpp>
#include <gdem/run/thermo.hpp>

#include <csignal>
#include <deque>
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
using sample = gdem::run::thermo_sample;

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
inline void check_restart_particles(const config& c, const gdem::particles<T>& p,
                                    const char* source = "run.restart") {
  const T tol = 1e-9;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const T d = 2 * p.radius[i];
    auto off = [&](const char* key, const std::string& what) {
      std::ostringstream os;
      os.precision(17);
      os << "particle " << p.id[i] << " of " << source << " " << what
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
    const auto& ph = s.restart->phase;
    if (ph && ph->name == "production" && ph->steps >= c.steps)
      throw gdem::parameter_error("run.steps", "the checkpoint has " + std::to_string(ph->steps) +
                                                   " production steps already; run.steps counts "
                                                   "them (pass a larger total)");
  } else if (!c.initial_state.empty()) {
    try {
      std::ifstream in(c.initial_state);
      std::string first;
      while (std::getline(in, first) && (first.empty() || first[0] == '#'))
        ;
      if (first.rfind("gdem_checkpoint", 0) == 0) {
        auto ck = gdem::io::read_checkpoint<T>(c.initial_state);
        s.particles = std::move(ck.p);
        s.cell = ck.cell;
      } else {
        auto d = gdem::io::read_lammps_data<T>(c.initial_state);
        s.particles = std::move(d.p);
        s.cell = d.cell;
      }
    } catch (const gdem::parameter_error& e) {
      throw gdem::parameter_error("run.initial_state", e.what());
    }
    check_restart_particles(c, s.particles, "run.initial_state");
    const T phi = s.particles.total_solid_volume() / s.cell.volume();
    if (c.type == "constant_volume" && c.volume_fraction < phi)
      throw gdem::parameter_error("ensemble.volume_fraction",
                                  "is below the phi " + std::to_string(phi) +
                                      " of run.initial_state (the preparation compresses)");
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
  s.cell_mass =
      c.cell_mass > 0 ? c.cell_mass : gdem::default_cell_mass(s.particles, T(c.cell_frequency));
  return s;
}

/// The files a run writes into run.output (run.overwrite removes them all first).
inline const std::vector<std::string>& output_files() {
  static const std::vector<std::string> f{"thermo.csv",           "run.json",
                                          "summary.json",         "state_final.txt",
                                          "state_checkpoint.txt", "state_last_good.txt",
                                          "dump.lammpstrj"};
  return f;
}

/// run.restart names a file inside run.output: that run is resumed in place.
inline bool resumes_in_place(const config& c) {
  if (c.restart.empty())
    return false;
  std::error_code ec;
  const fs::path dir = fs::absolute(c.restart, ec).parent_path();
  return fs::exists(c.output, ec) && fs::equivalent(dir, fs::path(c.output), ec);
}

/// Refuse to overwrite earlier results unless asked (or resuming in place).
inline void check_output(const config& c) {
  const fs::path out(c.output);
  if (fs::exists(out) && !fs::is_directory(out))
    throw gdem::parameter_error("run.output", "'" + c.output + "' exists and is not a folder");
  if (resumes_in_place(c)) {
    if (c.overwrite)
      throw gdem::parameter_error("run.overwrite", "would remove the run.restart file that "
                                                   "resumes the run in place");
    return;
  }
  if (!c.overwrite && (fs::exists(out / "thermo.csv") || fs::exists(out / "run.json")))
    throw gdem::parameter_error("run.output", "'" + c.output +
                                                  "' holds results of an earlier run; choose "
                                                  "another folder, pass --run.overwrite=true or "
                                                  "resume it with --run.restart=" +
                                                  c.output + "/state_checkpoint.txt");
}

/// SIGINT or SIGTERM received (the run stops after the current step).
inline volatile std::sig_atomic_t stop_signal = 0;
extern "C" inline void note_stop_signal(int sig) {
  stop_signal = sig;
  std::signal(sig, SIG_DFL); // a second signal ends the program at once
}
inline void install_signal_handlers() {
  std::signal(SIGINT, note_stop_signal);
  std::signal(SIGTERM, note_stop_signal);
}

/// Raised after a signal, once the state is checkpointed.
struct interrupted : std::runtime_error {
  int signal;
  interrupted(const std::string& what, int sig) : std::runtime_error(what), signal(sig) {}
};

/// Largest overlap at the start of production, in mean diameters, above which a run refuses
/// (without run.allow_overlap).
inline constexpr T overlap_bound = 0.05;

/// A dilute start (run.preparation = dilute) is dense, and the runaway checks start, once phi
/// first reaches this: the gas it starts from flows at I ~ 1-10.
inline constexpr T dilute_dense_phi = 0.4;

/// State shared by the phases of one run.
struct run_context {
  const config& cfg;
  const setup& su;
  gdem::io::json& meta;
  progress prog;
  gdem::run::thermo_writer thermo;
  bool opened = false;   ///< outputs created: an error from here on is recorded in run.json
  bool in_place = false; ///< resuming the run in run.output
  std::uint64_t global_step = 0;
  T time_offset = 0;
  // Where the run is in its protocol (the checkpoint's phase line).
  std::string phase = "preparation";
  std::uint64_t phase_steps = 0, phase_target = 0;
  gdem::mat3<T> f_offset = gdem::mat3<T>::Identity(); ///< F at the start of this production part
  // Last good state (particles, cell, cell momentum, springs), refreshed at every sample.
  gdem::io::checkpoint<T> good;
  std::uint64_t last_checkpoint = 0; ///< global step of the last state_checkpoint.txt
  bool exact_resume = false;         ///< resumed from a continuation block (bitwise)
  /// The runaway checks stop the run; false until a dilute start first reaches dilute_dense_phi.
  bool runaway_armed = true;
  T gas_floor = 0; ///< until then, a fall below this phi stops it
  /// The stress preparation's jammed test: its last samples (kept by checkpoints).
  std::deque<sample> jam_window;
  gdem::io::dump_writer dump; ///< dump.lammpstrj (run.dump_every > 0)

  run_context(const config& c, const setup& s, gdem::io::json& m)
      : cfg(c), su(s), meta(m), prog(c.progress) {}

  [[nodiscard]] fs::path out(const char* name) const { return fs::path(cfg.output) / name; }

  /// Integrator settings from the config: time step, threads, spatial sorting.
  [[nodiscard]] gdem::step_options<T> step_opts() const {
    gdem::step_options<T> o;
    o.dt = su.cal.dt;
    o.threads = cfg.threads;
    o.sort_every = cfg.sort_every;
    return o;
  }

  void write_meta() const { gdem::io::write_atomically(out("run.json").string(), meta.dump()); }

  /// Create run.output and thermo.csv (run.overwrite: remove an earlier run's files first;
  /// resuming in place: keep the rows up to the checkpoint's step and append after them).
  void open_outputs() {
    fs::create_directories(cfg.output);
    if (cfg.overwrite)
      for (const auto& f : output_files()) {
        fs::remove(fs::path(cfg.output) / f);
        fs::remove(fs::path(cfg.output) / (f + ".tmp"));
      }
    if (cfg.overwrite || resumes_in_place(cfg)) // contact files past a resumed state are stale
      remove_contact_files(cfg.overwrite ? 0 : su.restart->step);
    const std::string th = out("thermo.csv").string();
    in_place = resumes_in_place(cfg) && fs::exists(th);
    if (in_place) {
      const std::uint64_t upto = su.restart->step;
      gdem::io::keep_lines(th, [&](const std::string& line, std::size_t k) {
        return k == 0 ? line + "\n" == gdem::run::thermo_header()
                      : std::strtoull(line.c_str(), nullptr, 10) <= upto;
      });
      thermo.append(th);
    } else {
      thermo.create(th);
    }
    if (cfg.dump_every > 0) {
      const std::string du = out("dump.lammpstrj").string();
      if (in_place && fs::exists(du)) // frames past the checkpoint's step go
        keep_frames(du, su.restart->step);
      dump.open(du, !in_place);
    }
    meta["status"] = "running";
    write_meta();
    opened = true;
  }

  [[nodiscard]] gdem::io::checkpoint<T> capture_state(const auto& sim) const {
    auto ck = gdem::io::make_checkpoint(sim, time_offset + sim.time(), global_step);
    ck.phase =
        typename gdem::io::checkpoint<T>::run_phase{phase, phase_steps, phase_target, time_offset};
    std::vector<T> w; // the jammed test's window: p, phi, e_kin per sample
    for (const sample& x : jam_window)
      w.insert(w.end(), {x.p, x.phi, x.e_kin});
    ck.continuation->put("driver.jammed_window", 3, std::move(w));
    if (phase == "production")
      ck.deformation = gdem::mat3<T>(sim.cell().deformation_gradient() * f_offset);
    return ck;
  }

  /// Remove contacts.<step>.lammpstrj for steps above `after` (every one when 0).
  void remove_contact_files(std::uint64_t after) const {
    std::error_code ec;
    std::vector<fs::path> stale;
    for (const auto& e : fs::directory_iterator(cfg.output, ec)) {
      const std::string name = e.path().filename().string();
      if (name.rfind("contacts.", 0) != 0 || name.size() < 20 ||
          name.compare(name.size() - 10, 10, ".lammpstrj") != 0)
        continue;
      const std::string digits = name.substr(9, name.size() - 19);
      if (digits.find_first_not_of("0123456789") == std::string::npos &&
          (after == 0 || std::strtoull(digits.c_str(), nullptr, 10) > after))
        stale.push_back(e.path());
    }
    for (const auto& f : stale)
      fs::remove(f, ec);
  }

  /// Drop the frames of dump.lammpstrj after `upto` (and a cut last frame).
  static void keep_frames(const std::string& path, std::uint64_t upto) {
    std::ifstream in(path);
    std::string text, frame, line, prev;
    bool keep = false, complete = false;
    auto close_frame = [&] {
      if (keep && complete)
        text += frame;
      frame.clear();
    };
    while (std::getline(in, line)) {
      if (line == "ITEM: TIMESTEP")
        close_frame();
      if (prev == "ITEM: TIMESTEP")
        keep = std::strtoull(line.c_str(), nullptr, 10) <= upto;
      complete = !in.eof(); // the last line has its newline
      frame += line + "\n";
      prev = line;
    }
    close_frame();
    in.close();
    gdem::io::write_atomically(path, text);
  }

  /// A dump frame every run.dump_every steps (global step count).
  template <class Sim>
  void snapshot(const Sim& sim) {
    if (cfg.dump_every > 0 && global_step % cfg.dump_every == 0)
      write_frame(sim);
  }

  /// The dump frame now, and with run.dump_contacts the contact-network file of the same step.
  template <class Sim>
  void write_frame(const Sim& sim) {
    dump.write(sim, global_step);
    if (cfg.dump_contacts)
      gdem::io::write_atomically(
          out(("contacts." + std::to_string(global_step) + ".lammpstrj").c_str()).string(),
          gdem::io::lammps_contact_frame(gdem::io::contact_forces(sim), sim.cell(), global_step));
  }

  /// Keep the state as the last good one, and write state_checkpoint.txt at the first sample at
  /// or after each multiple of run.checkpoint_every.
  template <class Sim>
  void remember(const Sim& sim) {
    good = capture_state(sim);
    const std::uint64_t every = cfg.checkpoint_every;
    if (every > 0 && global_step / every > last_checkpoint / every) {
      gdem::io::write_checkpoint(out("state_checkpoint.txt").string(), good);
      last_checkpoint = global_step;
    }
  }

  /// After every step: on SIGINT or SIGTERM, checkpoint the current state and stop.
  template <class Sim>
  void poll(const Sim& sim) {
    if (stop_signal == 0)
      return;
    const int sig = stop_signal;
    gdem::io::write_checkpoint(out("state_checkpoint.txt").string(), capture_state(sim));
    throw interrupted(std::string(sig == SIGINT ? "SIGINT" : "SIGTERM") + " at step " +
                          std::to_string(global_step) + " (" + phase + ")",
                      sig);
  }

  /// run.restart: give `sim` (built from the checkpoint's particles and cell) its springs and
  /// cell momentum, and continue the step count, time, phase and F from the checkpoint.
  template <class Sim>
  void resume(Sim& sim) {
    const auto& file = *su.restart;
    // Another law, ensemble or strategy than the file's run: the approximate restart.
    const bool matching =
        !file.continuation || sim.continues(*file.continuation, sim.state().size());
    const auto& ck = file;
    const gdem::io::resumed r = gdem::io::resume(sim, ck, matching);
    global_step = ck.step;
    last_checkpoint = ck.step;
    exact_resume = r.exact;
    // Exact: the simulation keeps its own time, the offset is the file's; else time restarts.
    time_offset = r.exact && ck.phase ? ck.phase->time_offset : ck.time;
    if (r.exact && ck.continuation->has("driver.jammed_window")) {
      const std::vector<T>& w = ck.continuation->reals("driver.jammed_window", 3);
      for (std::size_t k = 0; k + 2 < w.size(); k += 3) {
        sample x;
        x.p = w[k];
        x.phi = w[k + 1];
        x.e_kin = w[k + 2];
        jam_window.push_back(x);
      }
    }
    phase = ck.phase ? ck.phase->name : "production";
    phase_steps = ck.phase ? ck.phase->steps : 0;
    phase_target = ck.phase ? ck.phase->target : 0;
    if (ck.deformation && !r.exact) // exact: F continues from the cell's own reference
      f_offset = *ck.deformation;
    auto& m = meta["restart_result"];
    m["file"] = cfg.restart;
    m["in_place"] = in_place;
    m["exact"] = r.exact;
    if (!matching)
      m["not_exact_because"] = "the file's run has another contact law, ensemble or neighbour "
                               "strategy than this run";
    m["step"] = ck.step;
    m["time"] = ck.time;
    m["phase"] = phase;
    m["steps_in_phase"] = phase_steps;
    m["contacts_in_file"] = ck.contacts.size();
    m["springs_restored"] = r.contacts;
    m["cell_momentum_in_file"] = ck.cell_momentum.has_value();
    m["cell_momentum_restored"] = r.cell_momentum;
    m["particles"] = ck.p.size();
    good = capture_state(sim);
  }

  /// A thermo.csv row of the current state (refused when not finite).
  template <class Sim>
  sample measure(const Sim& sim, int phase_id, bool runaway_checks = false) {
    sample s = gdem::run::observe_thermo(sim, su.mean_diameter, cfg.density);
    if (phase_id == 1) {
      gdem::run::observe_microstructure(sim, s);
      s.f = s.f * f_offset;
    }
    s.step = global_step;
    s.time += time_offset;
    s.phase = phase_id;
    thermo.write(s);
    if (!s.sigma.allFinite() || !std::isfinite(s.e_kin))
      throw run_failure("non-finite stress or kinetic energy at step " +
                        std::to_string(global_step));
    if (runaway_checks && !runaway_armed)
      check_gas(s);
    else if (runaway_checks)
      check_runaway(s); // before remember(): the last good state stays the previous sample
    return s;
  }

  /// measure(), then the state kept as the last good one.
  template <class Sim>
  sample record(const Sim& sim, int phase_id, bool runaway_checks = false) {
    const sample s = measure(sim, phase_id, runaway_checks);
    remember(sim);
    return s;
  }

  /// The per-step bookkeeping of a preparation protocol's step k (after_step of
  /// gdem/run/protocol.hpp): the last good state at a sample, progress, dump frame, signals.
  template <class Sim>
  void prepared_step(const Sim& sim, std::uint64_t k, const sample* s, bool done) {
    if (s) {
      remember(sim);
      prog.update(k, s->phi, s->inertial, s->mu1, done);
    }
    snapshot(sim);
    poll(sim);
  }

  /// A dilute start before it is dense: stopped if the gas expands to half its starting phi.
  void check_gas(const sample& s) {
    runaway_armed = s.phi >= dilute_dense_phi;
    if (s.phi < gas_floor) {
      std::ostringstream os;
      os << "runaway dilation at step " << s.step << ": phi = " << s.phi
         << " fell below half its dilute start (" << 2 * gas_floor << ") before reaching "
         << dilute_dense_phi
         << "; the applied shear stress ratio is probably above the largest the flow can carry "
            "(no steady state)";
      throw run_failure(os.str());
    }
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

  /// The largest overlap at the start of production: refused above overlap_bound mean
  /// diameters, unless run.allow_overlap (then a warning in run.json).
  template <class Sim>
  void check_overlap(const Sim& sim) {
    std::vector<typename Sim::contact_sample> raw;
    sim.sample_contacts(raw);
    T worst = 0;
    const auto& p = sim.state();
    for (const auto& c : raw)
      worst = std::max(worst, p.radius[c.i] + p.radius[c.j] - c.branch.norm());
    worst /= su.mean_diameter;
    meta["production_start"]["max_overlap_over_diameter"] = worst;
    if (worst <= overlap_bound)
      return;
    std::ostringstream os;
    os << "largest overlap at the start of production is " << worst
       << " mean diameters, above the bound " << overlap_bound
       << " (the packing is too dense for the contact stiffness)";
    if (!cfg.allow_overlap)
      throw run_failure(os.str() + "; pass --run.allow_overlap=true to run anyway");
    std::cerr << "gdem-run: warning: " << os.str() << "\n";
    meta["warnings"].push_back(os.str());
  }

  /// Write the last good state and the diagnosis.
  void fail(const std::string& diagnosis) {
    gdem::io::write_checkpoint(out("state_last_good.txt").string(), good);
    meta["status"] = "failed";
    meta["diagnosis"] = diagnosis;
    meta["last_good_state"] = "state_last_good.txt";
    meta["last_good_step"] = good.step;
    meta["last_good_phase"] = good.phase ? good.phase->name : "preparation";
    write_meta();
  }
};

/// Production loop, generic in the simulation type: up to run.steps production steps in total
/// (a resumed production continues from the checkpoint's count).
template <class Sim>
void produce(Sim& sim, run_context& ctx, bool stress_controlled, bool resumed = false) {
  const auto& c = ctx.cfg;
  std::uint64_t k0 = 0;
  if (resumed && ctx.phase == "production") {
    k0 = ctx.phase_steps;
  } else {
    ctx.phase = "production";
    ctx.phase_steps = ctx.phase_target = 0;
    ctx.f_offset.setIdentity();
  }
  if (k0 >= c.steps)
    throw gdem::parameter_error("run.steps", "the checkpoint has " + std::to_string(k0) +
                                                 " production steps already; run.steps counts "
                                                 "them (pass a larger total)");
  if (!(resumed && ctx.exact_resume))
    sim.reset_deformation_reference();
  if (k0 == 0 || !resumed)
    ctx.check_overlap(sim);
  ctx.prog.begin("shear", c.steps, k0);
  if (!(resumed && ctx.in_place))
    ctx.record(sim, 1);
  for (std::uint64_t k = k0 + 1; k <= c.steps; ++k) {
    sim.step();
    ++ctx.global_step;
    ctx.phase_steps = k;
    if (k % c.sample_every == 0 || k == c.steps) {
      const sample s = ctx.record(sim, 1, stress_controlled);
      ctx.prog.update(k, s.phi, s.inertial, s.mu1, k == c.steps);
    }
    ctx.snapshot(sim);
    ctx.poll(sim);
  }
  if (c.dump_every > 0 && ctx.global_step % c.dump_every != 0) // the final state, off the grid
    ctx.write_frame(sim);
  ctx.prog.end();
}

/// Stress-controlled ensembles (constant_stress, per_component_stress, pressure_shear_rate).
template <class Law, class Ensemble, class Neighbour>
void run_stress(run_context& ctx, const Law& law, const Neighbour& nb) {
  const auto& c = ctx.cfg;
  const bool imposed_rate = std::is_same_v<Ensemble, gdem::pressure_shear_rate<T>>;
  const T tau = imposed_rate ? T(0) : c.shear_stress_ratio * c.pressure;
  const bool resumed = ctx.su.restart.has_value();
  const bool in_preparation =
      c.preparation == "compress_then_shear" &&
      (!resumed || (ctx.su.restart->phase && ctx.su.restart->phase->name == "preparation"));
  gdem::stress_control<T> sc{c.pressure, in_preparation ? T(0) : tau, ctx.su.cell_mass,
                             (imposed_rate && !in_preparation) ? c.shear_rate : T(0)};
  gdem::simulation sim(ctx.su.particles, ctx.su.cell, law, Ensemble(sc), nb, ctx.step_opts());
  if (resumed)
    ctx.resume(sim);
  else
    ctx.remember(sim);
  if (in_preparation) {
    ctx.phase = "preparation";
    ctx.prog.begin("compress", c.preparation_max_steps);
    const gdem::run::jammed_test test{.window = std::max<std::size_t>(20, 4000 / c.sample_every),
                                      .p_ext = c.pressure,
                                      .density = c.density,
                                      .particles = sim.state().size(),
                                      .mean_mass = ctx.su.mean_mass};
    const std::uint64_t g0 = ctx.global_step - ctx.phase_steps;
    auto at = [&](std::uint64_t k) {
      ctx.global_step = g0 + k;
      ctx.phase_steps = k;
    };
    // The window is ctx's: checkpoints keep it and an exact resume restores it.
    const gdem::run::preparation_outcome r = gdem::run::compress_until_jammed(
        sim, ctx.jam_window, test, ctx.phase_steps, c.preparation_max_steps, c.sample_every,
        [&](const auto& s, std::uint64_t k) {
          at(k);
          return ctx.measure(s, 0);
        },
        [&](const auto& s, std::uint64_t k, const sample* x, bool jam) {
          at(k);
          ctx.prepared_step(s, k, x, jam);
        });
    const std::uint64_t k = r.steps;
    const bool done = r.jammed;
    ctx.prog.end();
    ctx.jam_window.clear();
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
    produce(sim, ctx, true);
    return;
  }
  if (c.preparation == "dilute") { // from the gas, I and phi start beyond the runaway limits
    ctx.runaway_armed = false;
    ctx.gas_floor = T(0.5) * (c.initial_state.empty() ? T(c.initial_volume_fraction)
                                                      : sim.solid_volume_fraction());
  }
  produce(sim, ctx, true, resumed);
}

/// constant_volume: compression at an imposed isotropic rate, relaxation, then simple shear of
/// the same particles, cell and tangential springs.
template <class Law, class Neighbour>
void run_volume(run_context& ctx, const Law& law, const Neighbour& nb) {
  const auto& c = ctx.cfg;
  const auto& ck = ctx.su.restart;
  if (ck && !(ck->phase && ck->phase->name == "preparation")) {
    gdem::simulation sim(ctx.su.particles, ctx.su.cell, law, gdem::constant_volume<T>(c.shear_rate),
                         nb, ctx.step_opts());
    ctx.resume(sim);
    produce(sim, ctx, false, true);
    return;
  }
  const T dt = ctx.su.cal.dt;
  const T phi_start = ctx.su.particles.total_solid_volume() / ctx.su.cell.volume();
  const T target = c.volume_fraction;
  // phi(t) = phi0 exp(3 rate t): choose the step count, then the rate that lands exactly.
  std::uint64_t k0 = 0, n_comp = 0;
  if (ck) {
    k0 = ck->phase->steps;
    n_comp = ck->phase->target;
  } else {
    n_comp = gdem::run::compression_steps(phi_start, target, T(c.compression_rate), dt);
  }
  const T rate = gdem::run::compression_rate(phi_start, target, n_comp, k0, dt);
  gdem::simulation prep(ctx.su.particles, ctx.su.cell, law,
                        gdem::imposed_rate<T>(-rate * gdem::mat3<T>::Identity()), nb,
                        ctx.step_opts());
  ctx.phase = "preparation";
  ctx.phase_target = n_comp;
  if (ck)
    ctx.resume(prep);
  else
    ctx.remember(prep);
  const std::uint64_t n_relax = 5000;
  ctx.prog.begin("compress", n_comp + n_relax);
  const std::uint64_t g0 = ctx.global_step - k0;
  auto at = [&](std::uint64_t k) {
    ctx.global_step = g0 + k;
    ctx.phase_steps = k;
  };
  gdem::run::compress_and_relax(
      prep, k0, n_comp, n_relax, c.sample_every,
      [&](const auto& s, std::uint64_t k) {
        at(k);
        return ctx.measure(s, 0);
      },
      [&](const auto& s, std::uint64_t k, const sample* x, bool) {
        at(k);
        ctx.prepared_step(s, k, x, false);
      });
  ctx.prog.end();
  ctx.meta["preparation_result"]["steps"] = n_comp + n_relax;
  ctx.meta["preparation_result"]["compression_rate"] = rate;
  ctx.meta["preparation_result"]["phi"] = prep.solid_volume_fraction();
  ctx.time_offset += prep.time();
  gdem::simulation sim(prep.state(), prep.cell(), law, gdem::constant_volume<T>(c.shear_rate), nb,
                       ctx.step_opts());
  if constexpr (Law::has_history) { // the shear starts with the preparation's springs
    const auto springs = prep.contact_histories();
    ctx.meta["preparation_result"]["springs_in_preparation"] = springs.size();
    ctx.meta["preparation_result"]["springs_kept"] = sim.set_contact_histories(springs);
  }
  produce(sim, ctx, false);
}

template <class Law, class Neighbour>
void run_fixed(run_context& ctx, const Law& law, const Neighbour& nb) {
  gdem::simulation sim(ctx.su.particles, ctx.su.cell, law, gdem::fixed_cell<T>{}, nb,
                       ctx.step_opts());
  const bool resumed = ctx.su.restart.has_value();
  if (resumed)
    ctx.resume(sim);
  produce(sim, ctx, false, resumed);
}

} // namespace gdem_run
