// Downstream check: a two-sphere collision through the installed headers.
#include <gdem/gdem.hpp>

#include <cmath>
#include <cstdio>

int main() {
  using namespace gdem;
  const auto cal = calibrate_hooke<double>();
  particles<double> p;
  const triclinic_cell<double> cell(8.0, 8.0, 8.0);
  p.add_with_mass(cell.to_reduced({3.45, 4, 4}), 1.0, 1.0, {0.005, 0, 0});
  p.add_with_mass(cell.to_reduced({4.55, 4, 4}), 1.0, 1.0, {-0.005, 0, 0});
  simulation sim(p, cell, frictionless<double>({1.0, cal.gamma_n}), fixed_cell<double>{},
                 linked_cells<double>{}, cal.dt);
  const auto r = measure_collision(sim);
  const bool ok = r.completed && std::abs(r.contact_time / cal.tc - 1) < 0.01;
  std::printf("downstream_check (gdem %s): contact_time = %.5f (tc = %.5f) %s\n", gdem::version,
              r.contact_time, cal.tc, ok ? "OK" : "FAILED");
  return ok ? 0 : 1;
}
