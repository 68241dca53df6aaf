// Exact restarts (io/checkpoint.hpp continuation block, simulation::load_continuation): N steps
// straight equal N/2 steps, a checkpoint written to a file and read back into a new simulation,
// and N/2 more, bit for bit, for every law, ensemble and neighbour strategy, on one and two
// threads; a continuation from another run is refused by file, line and key.
#include "support/support.hpp"
#include "support/type_lists.hpp"

#include <gdem/gdem.hpp>
#include <gdem/io/checkpoint.hpp>

#include <doctest/doctest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace {

using T = double;

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("gdem_restart_" + name)).string();
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The packing of n particles the runs start from (built once per n: insertion is slow).
const std::pair<gdem::particles<T>, gdem::triclinic_cell<T>>& packing(std::size_t n) {
  static std::vector<std::pair<std::size_t, std::pair<gdem::particles<T>, gdem::triclinic_cell<T>>>>
      made;
  for (const auto& m : made)
    if (m.first == n)
      return m.second;
  made.emplace_back(n, gdem_test::dense_packing({.n = n, .phi = 0.6, .seed = 11, .v = 0.02}));
  return made.back().second;
}

struct run_shape {
  std::size_t n = 300;
  std::uint64_t half = 120; ///< steps before and after the checkpoint
  unsigned threads = 1;
  std::size_t sort_every = 3;
  double pressure = 0; ///< stress ensembles: p_ext (0: gdem_test::make_ensemble's)
};

/// The ensemble of a run: gdem_test::make_ensemble's, or one at pressure `p` (tau = 0.4 p).
template <class E>
E ensemble_at(std::size_t n, double p) {
  if (p == 0 || std::is_same_v<E, gdem::fixed_cell<T>> ||
      std::is_same_v<E, gdem::constant_volume<T>>)
    return gdem_test::make_ensemble<E>(n);
  if constexpr (std::is_same_v<E, gdem::pressure_shear_rate<T>>)
    return E({.pressure = p, .cell_mass = gdem::default_cell_mass<T>(n), .shear_rate = 1e-3});
  else if constexpr (std::is_constructible_v<E, gdem::stress_control<T>>)
    return E(gdem::stress_control<T>{
        .pressure = p, .shear_stress = 0.4 * p, .cell_mass = gdem::default_cell_mass<T>(n)});
  else
    return gdem_test::make_ensemble<E>(n);
}

/// Run `half` steps, checkpoint through a file, run `half` more; a new simulation resumed from
/// the file runs `half` steps: both end in the same bits (state, forces, cell, stress and the
/// whole checkpoint text, continuation included).
template <class Law, class Ensemble, class Neighbour>
void straight_equals_restarted(const run_shape& rs) {
  const std::string what = std::string(Law::name) + " " + Ensemble::name + " " + Neighbour::name;
  CAPTURE(what);
  CAPTURE(rs.threads);
  const auto& [p, c] = packing(rs.n);
  gdem::step_options<T> opt;
  opt.dt = gdem::calibrate_hooke<double>(0.3).dt;
  opt.threads = rs.threads;
  opt.sort_every = rs.sort_every;
  auto make = [&](const gdem::particles<T>& p0, const gdem::triclinic_cell<T>& c0) {
    return gdem::simulation(p0, c0, gdem_test::damped_friction_law<Law>(),
                            ensemble_at<Ensemble>(rs.n, rs.pressure),
                            gdem_test::make_strategy<Neighbour>(), opt);
  };
  auto a = make(p, c);
  a.run(rs.half);
  const std::string mid = temp_path("mid.txt"), end_a = temp_path("end_a.txt"),
                    end_b = temp_path("end_b.txt");
  gdem::io::write_checkpoint(mid, gdem::io::make_checkpoint(a, a.time(), a.step_count()));
  a.run(rs.half);
  if (rs.threads > 1)
    CHECK(a.force_parts() > 0); // the threaded force pass ran

  const auto back = gdem::io::read_checkpoint<T>(mid);
  REQUIRE(back.continuation.has_value());
  auto b = make(back.p, back.cell);
  const gdem::io::resumed r = gdem::io::resume(b, back);
  CHECK(r.exact);
  b.run(rs.half);

  REQUIRE(a.state().size() == b.state().size());
  bool same = true;
  for (std::size_t i = 0; i < a.state().size(); ++i)
    same = same && a.state().id[i] == b.state().id[i] && a.state().s[i] == b.state().s[i] &&
           a.state().v[i] == b.state().v[i] && a.state().w[i] == b.state().w[i] &&
           a.state().f[i] == b.state().f[i] && a.state().torque[i] == b.state().torque[i];
  CHECK(same);
  CHECK(a.cell().h() == b.cell().h());
  CHECK(a.stress() == b.stress());
  CHECK(a.step_count() == b.step_count());
  CHECK(a.time() == b.time());
  gdem::io::write_checkpoint(end_a, gdem::io::make_checkpoint(a, a.time(), a.step_count()));
  gdem::io::write_checkpoint(end_b, gdem::io::make_checkpoint(b, b.time(), b.step_count()));
  CHECK(slurp(end_a) == slurp(end_b));
  CHECK(slurp(mid).rfind("gdem_checkpoint 4\n", 0) == 0);
  std::remove(mid.c_str());
  std::remove(end_a.c_str());
  std::remove(end_b.c_str());
}

template <class Law, class Ensemble, class... Strategies>
void over_strategies(const run_shape& rs, std::tuple<Strategies...>*) {
  (straight_equals_restarted<Law, Ensemble, Strategies>(rs), ...);
}

/// A history that is a struct: Hooke's tangential spring and the path length the spring has
/// moved (a checkpoint keeps it through history_with_reals).
struct spring_and_slip {
  gdem::vec3<T> spring = gdem::vec3<T>::Zero();
  T slip = 0;
  static constexpr std::size_t checkpoint_reals = 4;
  void to_reals(T* out) const {
    out[0] = spring[0], out[1] = spring[1], out[2] = spring[2], out[3] = slip;
  }
  static spring_and_slip from_reals(const T* in) {
    return {gdem::vec3<T>(in[0], in[1], in[2]), in[3]};
  }
};

/// Hooke with a normal repulsion that grows with the slip: a restart that lost the slip (or
/// the spring) would move the particles differently.
struct slip_hooke {
  using scalar_type = T;
  using history_type = spring_and_slip;
  using params = gdem::hooke<T>::params;
  static constexpr bool has_history = true;
  static constexpr bool needs_spin = gdem::hooke<T>::needs_spin;
  static constexpr const char* name = "slip_hooke";
  gdem::hooke<T> inner;
  explicit slip_hooke(const params& p) : inner(p) {}

  gdem::contact_result<T> evaluate(const gdem::contact_geometry<T>& g, history_type& h,
                                   T dt) const {
    const gdem::vec3<T> before = h.spring;
    gdem::contact_result<T> r = inner.evaluate(g, h.spring, dt);
    h.slip += (h.spring - before).norm();
    const T extra = T(0.1) * inner.parameters().kn * std::min(h.slip, T(1e-4)); // bounded
    r.force_i += extra * g.n;
    r.normal_force += extra;
    return r;
  }
  [[nodiscard]] T energy(const gdem::contact_geometry<T>& g, const history_type& h) const {
    return inner.energy(g, h.spring);
  }
  static bool is_active(const history_type& h) {
    return h.slip != T(0) || gdem::hooke<T>::is_active(h.spring);
  }
  static history_type reversed(const history_type& h) { return {gdem::vec3<T>(-h.spring), h.slip}; }
  [[nodiscard]] T max_frequency(T me_min, T reff_max) const {
    return inner.max_frequency(me_min, reff_max);
  }
};

} // namespace

TEST_CASE_TEMPLATE_DEFINE("a restart from a checkpoint file continues bitwise, every strategy",
                          Ensemble, restart_ensembles) {
  over_strategies<gdem::hooke<T>, Ensemble>(run_shape{},
                                            static_cast<gdem_test::all_strategies*>(nullptr));
}
TEST_CASE_TEMPLATE_APPLY(restart_ensembles, gdem_test::all_ensembles);

TEST_CASE_TEMPLATE_DEFINE("a restart continues bitwise for every law's history", Law,
                          restart_laws) {
  over_strategies<Law, gdem::constant_stress<T>>(
      run_shape{}, static_cast<gdem_test::verlet_strategies*>(nullptr));
  straight_equals_restarted<Law, gdem::constant_volume<T>, gdem::nested_verlet_list<T>>(
      run_shape{});
}
TEST_CASE_TEMPLATE_APPLY(restart_laws, gdem_test::all_laws);

/// The pressure of a packing in a fixed cell (so that a barostat at it keeps the list dense).
double packing_pressure(std::size_t n) {
  const auto& [p, c] = packing(n);
  gdem::simulation s(p, c, gdem_test::damped_friction_law<gdem::hooke<T>>(), gdem::fixed_cell<T>{},
                     gdem::verlet_list<T>(0.2), gdem::calibrate_hooke<double>(0.3).dt);
  return s.pressure();
}

template <class... Ensembles>
void threaded_over_ensembles(const run_shape& rs, std::tuple<Ensembles...>*) {
  (straight_equals_restarted<gdem::hooke<T>, Ensembles, gdem::nested_verlet_list<T>>(rs), ...);
}

TEST_CASE("a restart continues bitwise on two threads") {
  const run_shape rs{
      .n = 3000, .half = 8, .threads = 2, .sort_every = 2, .pressure = packing_pressure(3000)};
  over_strategies<gdem::hooke<T>, gdem::constant_stress<T>>(
      rs, static_cast<gdem_test::threaded_strategies*>(nullptr));
  threaded_over_ensembles(rs, static_cast<gdem_test::all_ensembles*>(nullptr));
}

namespace {
/// Line number (1-based) of the first line of `text` that starts with `start`.
std::size_t line_of(const std::string& text, const std::string& start) {
  std::istringstream in(text);
  std::string line;
  for (std::size_t k = 1; std::getline(in, line); ++k)
    if (line.rfind(start, 0) == 0)
      return k;
  return 0;
}
} // namespace

TEST_CASE("a continuation from another run or a cut one is refused by file, line and key") {
  auto [p, c] = gdem_test::dense_packing({.n = 200, .phi = 0.6, .seed = 3, .v = 0.02});
  const T dt = gdem::calibrate_hooke<double>(0.3).dt;
  gdem::simulation a(p, c, gdem_test::damped_friction_law<gdem::hooke<T>>(),
                     gdem_test::make_ensemble<gdem::constant_stress<T>>(200),
                     gdem::verlet_list<T>(0.2), dt);
  a.run(20);
  const std::string path = temp_path("other.txt");
  gdem::io::write_checkpoint(path, gdem::io::make_checkpoint(a, a.time(), a.step_count()));
  const std::string text = slurp(path);
  const auto ck = gdem::io::read_checkpoint<T>(path);
  {
    gdem::simulation b(ck.p, ck.cell, gdem_test::damped_friction_law<gdem::hooke<T>>(),
                       gdem_test::make_ensemble<gdem::constant_stress<T>>(200),
                       gdem::nested_verlet_list<T>(0.2, 0.02), dt);
    const std::string what = path + ":" + std::to_string(line_of(text, "table strategy")) +
                             ": continuation key 'strategy'";
    CHECK_THROWS_WITH_AS(gdem::io::resume(b, ck), doctest::Contains(what.c_str()),
                         gdem::parameter_error);
  }
  {
    gdem::simulation b(ck.p, ck.cell, gdem_test::damped_friction_law<gdem::hertz_mindlin<T>>(),
                       gdem_test::make_ensemble<gdem::constant_stress<T>>(200),
                       gdem::verlet_list<T>(0.2), dt);
    const std::string what =
        path + ":" + std::to_string(line_of(text, "table law")) + ": continuation key 'law'";
    CHECK_THROWS_WITH_AS(gdem::io::resume(b, ck), doctest::Contains(what.c_str()),
                         gdem::parameter_error);
  }
  // Cut before "end": refused, never read as a checkpoint without its continuation.
  std::ofstream(path) << text.substr(0, text.rfind("end\n"));
  CHECK_THROWS_WITH_AS(gdem::io::read_checkpoint<T>(path),
                       doctest::Contains("unexpected end of file, expected 'end'"),
                       gdem::parameter_error);
  const std::size_t cut = line_of(text, "table pairs.list") + 1;
  std::istringstream in(text);
  std::string line, head;
  for (std::size_t k = 1; k < cut && std::getline(in, line); ++k)
    head += line + "\n";
  std::ofstream(path) << head;
  CHECK_THROWS_WITH_AS(gdem::io::read_checkpoint<T>(path),
                       doctest::Contains("unexpected end of file, expected continuation row"),
                       gdem::parameter_error);
  std::ofstream(path) << head << "1 x\n";
  const std::string bad = path + ":" + std::to_string(cut) + ": table 'pairs.list': 'x'";
  CHECK_THROWS_WITH_AS(gdem::io::read_checkpoint<T>(path), doctest::Contains(bad.c_str()),
                       gdem::parameter_error);
  std::remove(path.c_str());
}

TEST_CASE("a restart continues bitwise for a law whose history is a struct") {
  static_assert(gdem::history_with_reals<spring_and_slip, T>);
  static_assert(gdem::detail::history_components<spring_and_slip, T>() == 4);
  // The slip builds up and matters: a continuation with the slips zeroed goes elsewhere.
  const auto& [p, c] = packing(300);
  const T dt = gdem::calibrate_hooke<double>(0.3).dt;
  auto make = [&](const gdem::particles<T>& p0, const gdem::triclinic_cell<T>& c0) {
    return gdem::simulation(p0, c0, gdem_test::damped_friction_law<slip_hooke>(),
                            gdem::fixed_cell<T>{}, gdem::verlet_list<T>(0.2), dt);
  };
  auto a = make(p, c);
  a.run(60);
  T slip = 0;
  for (const auto& h : a.contact_histories())
    slip = std::max(slip, h.h.slip);
  CHECK(slip > 0);
  auto ck = gdem::io::make_checkpoint(a, a.time(), a.step_count());
  for (auto& t : ck.continuation->tables)
    if (t.key == "pairs.history") {
      REQUIRE(t.cols == 4);
      for (std::size_t k = 3; k < t.reals.size(); k += 4)
        t.reals[k] = 0;
    }
  auto b = make(ck.p, ck.cell);
  CHECK(gdem::io::resume(b, ck).exact);
  a.run(60);
  b.run(60);
  CHECK(a.state().s != b.state().s);
  over_strategies<slip_hooke, gdem::constant_stress<T>>(
      run_shape{}, static_cast<gdem_test::verlet_strategies*>(nullptr));
  straight_equals_restarted<slip_hooke, gdem::constant_volume<T>, gdem::nested_verlet_list<T>>(
      run_shape{});
  straight_equals_restarted<slip_hooke, gdem::constant_stress<T>, gdem::nested_verlet_list<T>>(
      run_shape{
          .n = 3000, .half = 8, .threads = 2, .sort_every = 2, .pressure = packing_pressure(3000)});
}
