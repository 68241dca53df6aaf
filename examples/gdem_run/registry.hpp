// gdem-run: the policies it can run, one table per kind (contact law, ensemble, neighbour
// strategy). Each entry is a type with its name, the kind-specific keys it reads and its runner;
// the config validation, the --help lists and the dispatch are all derived from these tables.
#pragma once

#include "driver.hpp"

#include <array>
#include <string_view>
#include <tuple>

namespace gdem_run {

// ---- contact laws: run(ctx) builds the law once and hands it to start() (dispatch_<law>.cpp) --
struct hooke_entry {
  static constexpr std::string_view name = "hooke";
  static constexpr std::array<std::string_view, 4> uses{"contact.friction", "contact.kt_over_kn",
                                                        "contact.gamma_t_over_gamma_n",
                                                        "contact.lever_arm"};
  static void run(run_context& ctx);
};
struct frictionless_entry {
  static constexpr std::string_view name = "frictionless";
  static constexpr std::array<std::string_view, 0> uses{};
  static void run(run_context& ctx);
};
struct hertz_mindlin_entry {
  static constexpr std::string_view name = "hertz_mindlin";
  static constexpr std::array<std::string_view, 4> uses = hooke_entry::uses;
  static void run(run_context& ctx);
};
using law_table = std::tuple<hooke_entry, frictionless_entry, hertz_mindlin_entry>;

// ---- ensembles ------------------------------------------------------------------------------
inline constexpr std::array<std::string_view, 8> stress_keys{
    "ensemble.pressure",       "ensemble.cell_mass",         "ensemble.cell_frequency",
    "run.preparation",         "run.preparation_max_steps",  "run.max_inertial_number",
    "run.min_volume_fraction", "ensemble.shear_stress_ratio"};
template <class Ensemble>
struct stress_entry {
  static constexpr std::array<std::string_view, 8> uses = stress_keys;
  static constexpr gdem::steady_signals steady = gdem::stress_controlled_signals;
  template <class Law, class Nb>
  static void run(run_context& ctx, const Law& law, const Nb& nb) {
    run_stress<Law, Ensemble>(ctx, law, nb);
  }
};
struct constant_stress_entry : stress_entry<gdem::constant_stress<T>> {
  static constexpr std::string_view name = "constant_stress";
};
struct per_component_stress_entry : stress_entry<gdem::per_component_stress<T>> {
  static constexpr std::string_view name = "per_component_stress";
};
struct pressure_shear_rate_entry {
  static constexpr std::string_view name = "pressure_shear_rate";
  static constexpr std::array<std::string_view, 8> uses{
      "ensemble.pressure",       "ensemble.cell_mass",        "ensemble.cell_frequency",
      "run.preparation",         "run.preparation_max_steps", "run.max_inertial_number",
      "run.min_volume_fraction", "ensemble.shear_rate"};
  static constexpr gdem::steady_signals steady = gdem::pressure_rate_signals;
  template <class Law, class Nb>
  static void run(run_context& ctx, const Law& law, const Nb& nb) {
    run_stress<Law, gdem::pressure_shear_rate<T>>(ctx, law, nb);
  }
};
struct constant_volume_entry {
  static constexpr std::string_view name = "constant_volume";
  static constexpr std::array<std::string_view, 3> uses{
      "ensemble.shear_rate", "ensemble.volume_fraction", "run.compression_rate"};
  static constexpr gdem::steady_signals steady = gdem::fixed_volume_signals;
  template <class Law, class Nb>
  static void run(run_context& ctx, const Law& law, const Nb& nb) {
    run_volume(ctx, law, nb);
  }
};
struct fixed_cell_entry {
  static constexpr std::string_view name = "fixed_cell";
  static constexpr std::array<std::string_view, 0> uses{};
  static constexpr gdem::steady_signals steady = gdem::fixed_volume_signals;
  template <class Law, class Nb>
  static void run(run_context& ctx, const Law& law, const Nb& nb) {
    run_fixed(ctx, law, nb);
  }
};
using ensemble_table =
    std::tuple<constant_stress_entry, per_component_stress_entry, constant_volume_entry,
               pressure_shear_rate_entry, fixed_cell_entry>;

// ---- neighbour strategies -------------------------------------------------------------------
struct nested_verlet_list_entry {
  static constexpr std::string_view name = "nested_verlet_list";
  static constexpr std::array<std::string_view, 2> uses{"neighbour.skin", "neighbour.inner_skin"};
  static auto make(const config& c) { return gdem::nested_verlet_list<T>(c.skin, c.inner_skin); }
};
struct verlet_list_entry {
  static constexpr std::string_view name = "verlet_list";
  static constexpr std::array<std::string_view, 1> uses{"neighbour.skin"};
  static auto make(const config& c) { return gdem::verlet_list<T>(c.skin); }
};
struct linked_cells_entry {
  static constexpr std::string_view name = "linked_cells";
  static constexpr std::array<std::string_view, 0> uses{};
  static auto make(const config&) { return gdem::linked_cells<T>{}; }
};
struct all_pairs_entry {
  static constexpr std::string_view name = "all_pairs";
  static constexpr std::array<std::string_view, 0> uses{};
  static auto make(const config&) { return gdem::all_pairs<T>{}; }
};
using strategy_table =
    std::tuple<nested_verlet_list_entry, verlet_list_entry, linked_cells_entry, all_pairs_entry>;

// ---- derived: the catalogue (validation, --help) and the dispatch -----------------------------
template <class Table>
std::vector<policy_info> describe_table() {
  std::vector<policy_info> out;
  std::apply(
      [&](auto... e) {
        (out.push_back(
             {std::string(decltype(e)::name),
              std::vector<std::string>(decltype(e)::uses.begin(), decltype(e)::uses.end())}),
         ...);
      },
      Table{});
  return out;
}

inline catalogue make_catalogue() {
  return {describe_table<law_table>(), describe_table<ensemble_table>(),
          describe_table<strategy_table>()};
}

/// Calls f(entry) for the entry of `Table` named `name` (validate() has checked it exists).
template <class Table, class F>
void with_entry(const std::string& name, F&& f) {
  std::apply([&](auto... e) { ((decltype(e)::name == name ? f(e) : void()), ...); }, Table{});
}

template <class Law, class Nb>
void run_ensemble(run_context& ctx, const Law& law, const Nb& nb) {
  with_entry<ensemble_table>(ctx.cfg.type,
                             [&](auto e) { decltype(e)::template run<Law, Nb>(ctx, law, nb); });
}

/// Every law's runner ends here with its one law object: the checks that need it (time step),
/// then the outputs are opened and the chosen strategy and ensemble run.
template <class Law>
void start(run_context& ctx, const Law& law) {
  try {
    gdem::check_time_step(law, ctx.su.particles, ctx.su.cal.dt,
                          gdem::step_options<T>{}.max_dt_omega);
  } catch (const gdem::parameter_error& e) {
    throw gdem::parameter_error("run.dt_over_tc", e.what());
  }
  ctx.open_outputs();
  with_entry<strategy_table>(ctx.cfg.strategy,
                             [&](auto e) { run_ensemble(ctx, law, decltype(e)::make(ctx.cfg)); });
}

inline void run_law(run_context& ctx) {
  with_entry<law_table>(ctx.cfg.law, [&](auto e) { decltype(e)::run(ctx); });
}

} // namespace gdem_run
