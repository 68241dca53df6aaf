// gdem/integrate/detail/continuation.hpp — the exact continuation state of a simulation: what
// its next step reads beyond the particles and the cell (docs/architecture.md, "Restarts").
//
// save() adds the tables to a state_record; load() gives a simulation, built with the same law,
// ensemble and strategy types, the particles (in the saved slot order), the cell and those
// tables, after which its next step is bitwise the one the saved simulation would have taken
// (at the same thread count). The tables: the names of the law, ensemble and strategy and N
// (refused when they differ from the run), forces and torques, the cell's deformation
// reference and flip product, the ensemble's dynamic state (restartable_ensemble), the step,
// time, flip and contact counters, the internal stress and its parts, the kick's kinetic sums,
// the pair list in its order with its histories and touched flags, the spatial-sort counters
// and the strategy's state (restartable; otherwise it is rebuilt: not exact).
#pragma once

#include "gdem/contact/history.hpp"
#include "gdem/core/particles.hpp"
#include "gdem/core/state_record.hpp"
#include "gdem/ensemble/concepts.hpp"
#include "gdem/neighbour/concepts.hpp"

#include <algorithm>
#include <string>
#include <vector>

namespace gdem::detail {

template <class Sim>
struct continuation {
  using T = typename Sim::scalar_type;

  static void save(const Sim& s, state_record<T>& rec) {
    rec.put_name("law", name_of<typename Sim::law_type>());
    rec.put_name("ensemble", name_of<typename Sim::ensemble_type>());
    rec.put_name("strategy", name_of<typename Sim::neighbour_type>());
    rec.put_ints("particles", 1, {s.p_.size()});
    rec.put("particles.force", 3, flat(s.p_.f));
    rec.put("particles.torque", 3, flat(s.p_.torque));
    rec.put_mat("cell.reference", s.cell_.h_init());
    mat3<T> flips = s.cell_.flip_product().template cast<T>();
    rec.put_mat("cell.flip_product", flips);
    if constexpr (restartable_ensemble<typename Sim::ensemble_type>)
      rec.put("ensemble.state", 1, s.ens_.continuation_state());
    rec.put_ints("counters", 1, {s.steps_, s.flips_, s.contacts_, s.force_bearing_});
    rec.put_scalars("time", {s.time_, s.kinetic2_});
    rec.put_ints("flags", 1,
                 {s.force_rebuild_, s.forces_zeroed_, s.torques_zero_, s.motion_noted_,
                  s.kinetic_fresh_, s.stress_current_});
    rec.put_mat("virial", s.virial_);
    rec.put_mat("stress", s.sigma_);
    rec.put_mat("kinetic", s.kinetic_);
    rec.put("kinetic_parts", 6, s.kinetic_parts_);
    rec.put("motion", 1, s.motion_);
    s.sort_.save(rec);
    s.pairs_.save(rec);
    if constexpr (restartable<typename Sim::neighbour_type>)
      s.nb_.save_state(rec);
  }

  /// Whether the tables are of a run with this law, ensemble, strategy and N (load() refuses
  /// the others); a block missing those keys counts as matching, so that load() names them.
  static bool matches(const state_record<T>& rec, std::size_t n) {
    auto same = [&](const char* key, const std::string& run) {
      return !rec.has(key) || rec.name(key) == run;
    };
    return same("law", name_of<typename Sim::law_type>()) &&
           same("ensemble", name_of<typename Sim::ensemble_type>()) &&
           same("strategy", name_of<typename Sim::neighbour_type>()) &&
           (!rec.has("particles") || rec.count("particles") == n);
  }

  static void load(Sim& s, const particles<T>& p, const triclinic_cell<T>& cell,
                   const state_record<T>& rec) {
    const std::size_t n = p.size();
    same_name(rec, "law", name_of<typename Sim::law_type>());
    same_name(rec, "ensemble", name_of<typename Sim::ensemble_type>());
    same_name(rec, "strategy", name_of<typename Sim::neighbour_type>());
    if (rec.count("particles") != n)
      rec.fail("particles", "the checkpoint's continuation is for " +
                                std::to_string(rec.count("particles")) +
                                " particles, the run has " + std::to_string(n));
    s.p_ = p;
    unflat(rec, "particles.force", n, s.p_.f);
    unflat(rec, "particles.torque", n, s.p_.torque);
    const mat3<T> flips = rec.mat("cell.flip_product");
    s.cell_.restore(cell.h(), rec.mat("cell.reference"), flips.template cast<long long>());
    if constexpr (restartable_ensemble<typename Sim::ensemble_type>) {
      const std::vector<T>& e = rec.reals("ensemble.state", 1);
      if (e.size() != s.ens_.continuation_state().size())
        rec.fail("ensemble.state",
                 "expected " + std::to_string(s.ens_.continuation_state().size()) + " values");
      s.ens_.set_continuation_state(e);
    }
    const auto& c = rec.ints("counters", 1, 4);
    s.steps_ = c[0];
    s.flips_ = static_cast<std::size_t>(c[1]);
    s.contacts_ = static_cast<std::size_t>(c[2]);
    s.force_bearing_ = static_cast<std::size_t>(c[3]);
    const auto& t = rec.reals("time", 2, 1);
    s.time_ = t[0];
    s.kinetic2_ = t[1];
    const auto& f = rec.ints("flags", 1, 6);
    s.force_rebuild_ = f[0] != 0;
    s.forces_zeroed_ = f[1] != 0;
    s.torques_zero_ = f[2] != 0;
    s.motion_noted_ = f[3] != 0;
    s.kinetic_fresh_ = f[4] != 0;
    s.stress_current_ = f[5] != 0;
    s.virial_ = rec.mat("virial");
    s.sigma_ = rec.mat("stress");
    s.kinetic_ = rec.mat("kinetic");
    s.kinetic_parts_ = rec.reals("kinetic_parts", 6);
    s.motion_ = rec.reals("motion", 1);
    s.sort_.load(rec);
    s.pairs_.load(rec, n);
    if constexpr (restartable<typename Sim::neighbour_type>)
      s.nb_.load_state(rec, n);
    else
      s.force_rebuild_ = true;
    s.plan_parts(); // the parts follow from the list, as after the run's last list change
  }

  /// simulation::set_contact_histories (the approximate restart from histories by id).
  template <class H>
  static std::size_t give_histories(Sim& s, const std::vector<id_history<H>>& h) {
    const particle_id max_id = largest_id(s.p_);
    s.pairs_.give(h, max_id);
    s.force_rebuild_ = true;
    s.forces_zeroed_ = false;
    s.kinetic_fresh_ = false; // summed again in the (possibly new) particle order
    s.motion_noted_ = false;
    s.sort_.sort_at_next_build(s.opt_.sort_every);
    s.compute_forces(T(0));
    s.pairs_.restore_given(h, max_id, s.p_.id);
    s.compute_stress();
    return s.pairs_.history().active_count();
  }

  /// Forces, torques and stress of the current state without changing it: the springs are not
  /// advanced (history_dt = 0) and are afterwards exactly those before, also where that pass's
  /// Coulomb cap would have rescaled them.
  static void forces_of_state(Sim& s) {
    const auto h = s.contact_histories();
    s.compute_forces(T(0));
    s.pairs_.restore_given(h, largest_id(s.p_), s.p_.id);
    s.compute_stress();
  }

private:
  static particle_id largest_id(const particles<T>& p) {
    particle_id m = 0;
    for (const auto id : p.id)
      m = std::max(m, id);
    return m;
  }
  template <class X>
  static std::string name_of() {
    if constexpr (requires { X::name; })
      return X::name;
    else
      return "unnamed";
  }
  static void same_name(const state_record<T>& rec, const char* key, const std::string& run) {
    const std::string& saved = rec.name(key);
    if (saved != run)
      rec.fail(key, "the checkpoint continues a run with " + std::string(key) + " " + saved +
                        ", this run has " + run);
  }
  template <class A>
  static std::vector<T> flat(const A& a) {
    std::vector<T> v(3 * a.size());
    for (std::size_t i = 0; i < a.size(); ++i)
      for (int k = 0; k < 3; ++k)
        v[3 * i + static_cast<std::size_t>(k)] = a[i][k];
    return v;
  }
  template <class A>
  static void unflat(const state_record<T>& rec, const char* key, std::size_t n, A& a) {
    const std::vector<T>& v = rec.reals(key, 3, n);
    a.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      a[i] = vec3<T>(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
  }
};

} // namespace gdem::detail
