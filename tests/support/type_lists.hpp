// The policies every contract test runs over. A policy added to a list is tested by every test
// that iterates over it:
//   TEST_CASE_TEMPLATE_DEFINE("what holds", Law, id);  TEST_CASE_TEMPLATE_APPLY(id, all_laws);
// Sub-lists name a capability a test needs (friction, a Verlet skin, threaded builds).
#pragma once

#include <gdem/contact/frictionless.hpp>
#include <gdem/contact/hertz_mindlin.hpp>
#include <gdem/contact/hooke.hpp>
#include <gdem/ensemble/constant_stress.hpp>
#include <gdem/ensemble/constant_volume.hpp>
#include <gdem/ensemble/fixed_cell.hpp>
#include <gdem/ensemble/per_component_stress.hpp>
#include <gdem/ensemble/pressure_shear_rate.hpp>
#include <gdem/neighbour/all_pairs.hpp>
#include <gdem/neighbour/linked_cells.hpp>
#include <gdem/neighbour/nested_verlet_list.hpp>
#include <gdem/neighbour/verlet_list.hpp>

#include <cstddef>
#include <tuple>
#include <type_traits>

namespace gdem_test {

using all_laws =
    std::tuple<gdem::hooke<double>, gdem::hertz_mindlin<double>, gdem::frictionless<double>>;
/// Laws with Coulomb friction and a tangential spring.
using frictional_laws = std::tuple<gdem::hooke<double>, gdem::hertz_mindlin<double>>;

using all_strategies = std::tuple<gdem::all_pairs<double>, gdem::linked_cells<double>,
                                  gdem::verlet_list<double>, gdem::nested_verlet_list<double>>;
/// Strategies that keep a list between rebuilds (a skin, a rebuild test).
using verlet_strategies = std::tuple<gdem::verlet_list<double>, gdem::nested_verlet_list<double>>;
/// Strategies whose builds run on threads.
using threaded_strategies = std::tuple<gdem::linked_cells<double>, gdem::verlet_list<double>,
                                       gdem::nested_verlet_list<double>>;

using all_ensembles = std::tuple<gdem::fixed_cell<double>, gdem::constant_stress<double>,
                                 gdem::per_component_stress<double>, gdem::constant_volume<double>,
                                 gdem::pressure_shear_rate<double>>;

/// A strategy with the library's default skins (0.2, inner 0.02).
template <class S>
S make_strategy() {
  if constexpr (std::is_same_v<S, gdem::nested_verlet_list<double>>)
    return S(0.2, 0.02);
  else if constexpr (std::is_same_v<S, gdem::verlet_list<double>>)
    return S(0.2);
  else
    return S{};
}

/// An ensemble that drives the cell of n particles: p = 1e-4 and tau = 0.5 p (shear rate 1e-3
/// for the rate-controlled ones), W_g the default.
template <class E>
E make_ensemble(std::size_t n) {
  const gdem::stress_control<double> sc{
      .pressure = 1e-4, .shear_stress = 5e-5, .cell_mass = gdem::default_cell_mass<double>(n)};
  if constexpr (std::is_same_v<E, gdem::fixed_cell<double>>)
    return E{};
  else if constexpr (std::is_same_v<E, gdem::constant_volume<double>>)
    return E(1e-3);
  else if constexpr (std::is_same_v<E, gdem::pressure_shear_rate<double>>)
    return E({.pressure = sc.pressure, .cell_mass = sc.cell_mass, .shear_rate = 1e-3});
  else
    return E(sc);
}

} // namespace gdem_test
