// gdem/run/thermo.hpp — thermo.csv: one sample of a run's observables (docs/theory.md §5) per row.
//
// observe_thermo measures a sample of any simulation (stress, L, F, phi, contacts, energy);
// observe_microstructure adds Z2, Na0, the rattlers and the fabric tensor. thermo_row formats a
// sample as one row of the columns thermo_header names (%.10g numbers); parse_thermo_row and
// read_production_rows read such rows back. gdem-run writes the same file.
#pragma once

#include "gdem/core/linalg.hpp"
#include "gdem/core/types.hpp"
#include "gdem/io/files.hpp"
#include "gdem/measure/fabric.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

namespace gdem::run {

struct thermo_sample {
  std::uint64_t step = 0;
  double time = 0;
  int phase = 0; ///< 0 preparation, 1 production
  double phi = 0, p = 0;
  mat3<double> sigma = mat3<double>::Zero();
  mat3<double> l = mat3<double>::Zero();
  mat3<double> f = mat3<double>::Identity();
  double gamma_dot = 0, inertial = 0, mu1 = 0;
  std::size_t contacts = 0; ///< force-bearing contacts (F_n > 0)
  std::size_t touching = 0; ///< overlapping pairs
  double z = 0, e_kin = 0;
  std::size_t flips = 0, rebuilds = 0;
  double volume = 0;
  // Microstructure (production samples only; docs/theory.md §5).
  double z2 = 0, na0 = 0;
  std::size_t rattlers = 0;
  mat3<double> fabric = mat3<double>::Zero();
};

/// Contacts, rattlers, Z2 and the fabric tensor from one pass over the pair list.
template <class Sim>
void observe_microstructure(const Sim& sim, thermo_sample& s) {
  thread_local std::vector<typename Sim::contact_sample> raw;
  thread_local std::vector<contact_record<double>> rec;
  sim.sample_contacts(raw);
  rec.clear();
  for (const auto& c : raw)
    rec.push_back({c.i, c.j, c.normal, c.normal_force});
  const auto m = measure_microstructure(rec, sim.state().size(), sym<double>(s.l));
  s.z2 = m.counts.coordination_nonrattler;
  s.rattlers = m.counts.n_rattlers;
  s.na0 = m.fab.na0;
  s.fabric = m.fab.tensor;
}

/// gamma_dot = |D| = sqrt(D:D/2); tau = -sigma:D/(2 gamma_dot); I = gamma_dot a / sqrt(p/rho)
/// (the paper's inertial number, half of the one built on dv_x/dy).
template <class Sim>
thermo_sample observe_thermo(const Sim& sim, double mean_diameter, double density) {
  thermo_sample s;
  s.time = sim.time();
  s.sigma = sim.stress();
  s.p = s.sigma.trace() / 3.0;
  s.l = sim.ensemble().velocity_gradient();
  const mat3<double> d = sym<double>(s.l);
  s.gamma_dot = std::sqrt(0.5 * (d.array() * d.array()).sum());
  const double tau = s.gamma_dot > 0 ? -(s.sigma.array() * d.array()).sum() / (2 * s.gamma_dot) : 0;
  s.mu1 = s.p > 0 ? tau / s.p : 0.0;
  s.inertial = s.p > 0 ? s.gamma_dot * mean_diameter / std::sqrt(s.p / density) : 0.0;
  s.f = sim.cell().deformation_gradient();
  s.phi = sim.solid_volume_fraction();
  s.volume = sim.cell().volume();
  s.contacts = sim.force_bearing_count();
  s.touching = sim.contact_count();
  s.z = 2.0 * double(s.contacts) / double(sim.state().size());
  s.e_kin = sim.translational_energy();
  s.flips = sim.flip_count();
  s.rebuilds = sim.neighbour().rebuild_count();
  return s;
}

inline const char* thermo_header() {
  return "step,time,phase,phi,p,sigma_xx,sigma_yy,sigma_zz,sigma_xy,sigma_xz,sigma_yz,"
         "L_xx,L_xy,L_xz,L_yx,L_yy,L_yz,L_zx,L_zy,L_zz,gamma_dot,I,mu1,"
         "F_xx,F_xy,F_xz,F_yx,F_yy,F_yz,F_zx,F_zy,F_zz,contacts,touching,Z,Z2,Na0,E_kin,volume,"
         "flips,rebuilds,A_xx,A_xy,A_xz,A_yy,A_yz,A_zz\n";
}

/// One thermo.csv row, newline included (written to the file with one call, never cut).
inline std::string thermo_row(const thermo_sample& s) {
  std::string os;
  char buf[64];
  auto num = [&](double x) {
    std::snprintf(buf, sizeof buf, ",%.10g", x);
    os += buf;
  };
  auto count = [&](std::uint64_t n) { os += ',' + std::to_string(n); };
  os += std::to_string(s.step);
  num(s.time);
  count(std::uint64_t(s.phase));
  num(s.phi);
  num(s.p);
  num(s.sigma(0, 0)), num(s.sigma(1, 1)), num(s.sigma(2, 2));
  num(s.sigma(0, 1)), num(s.sigma(0, 2)), num(s.sigma(1, 2));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      num(s.l(i, j));
  num(s.gamma_dot), num(s.inertial), num(s.mu1);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      num(s.f(i, j));
  count(s.contacts), count(s.touching);
  num(s.z), num(s.z2), num(s.na0), num(s.e_kin), num(s.volume);
  count(s.flips), count(s.rebuilds);
  num(s.fabric(0, 0)), num(s.fabric(0, 1)), num(s.fabric(0, 2));
  num(s.fabric(1, 1)), num(s.fabric(1, 2)), num(s.fabric(2, 2));
  os += '\n';
  return os;
}

/// The sample of a row written by thermo_row (false for a row that does not parse).
inline bool parse_thermo_row(const std::string& line, thermo_sample& s) {
  std::vector<double> x;
  const char* c = line.c_str();
  while (*c != '\0' && *c != '\n') {
    char* end = nullptr;
    x.push_back(std::strtod(c, &end));
    if (end == c)
      return false;
    c = end;
    if (*c == ',')
      ++c;
  }
  if (x.size() != 47)
    return false;
  std::size_t k = 0;
  s.step = std::uint64_t(x[k++]);
  s.time = x[k++];
  s.phase = int(x[k++]);
  s.phi = x[k++];
  s.p = x[k++];
  s.sigma(0, 0) = x[k++], s.sigma(1, 1) = x[k++], s.sigma(2, 2) = x[k++];
  s.sigma(0, 1) = s.sigma(1, 0) = x[k++];
  s.sigma(0, 2) = s.sigma(2, 0) = x[k++];
  s.sigma(1, 2) = s.sigma(2, 1) = x[k++];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      s.l(i, j) = x[k++];
  s.gamma_dot = x[k++], s.inertial = x[k++], s.mu1 = x[k++];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      s.f(i, j) = x[k++];
  s.contacts = std::size_t(x[k++]), s.touching = std::size_t(x[k++]);
  s.z = x[k++], s.z2 = x[k++], s.na0 = x[k++], s.e_kin = x[k++], s.volume = x[k++];
  s.flips = std::size_t(x[k++]), s.rebuilds = std::size_t(x[k++]);
  s.fabric(0, 0) = x[k++], s.fabric(0, 1) = s.fabric(1, 0) = x[k++];
  s.fabric(0, 2) = s.fabric(2, 0) = x[k++], s.fabric(1, 1) = x[k++];
  s.fabric(1, 2) = s.fabric(2, 1) = x[k++], s.fabric(2, 2) = x[k++];
  return true;
}

/// The production rows (phase 1) of a thermo.csv file; at most max_samples are kept (beyond,
/// every other row is dropped and the stride doubles).
inline std::vector<thermo_sample> read_production_rows(const std::string& path,
                                                       std::size_t max_samples = 1 << 17) {
  std::ifstream in(path);
  std::vector<thermo_sample> rows;
  std::string line;
  std::size_t stride = 1, seen = 0;
  std::getline(in, line); // header
  while (std::getline(in, line)) {
    thermo_sample s;
    if (!parse_thermo_row(line, s) || s.phase != 1)
      continue;
    if (seen++ % stride != 0)
      continue;
    rows.push_back(s);
    if (rows.size() >= max_samples) {
      std::size_t w = 0;
      for (std::size_t r = 0; r < rows.size(); r += 2)
        rows[w++] = rows[r];
      rows.resize(w);
      stride *= 2;
      seen = 1; // the row just kept is at the new stride's origin
    }
  }
  return rows;
}

/// thermo.csv: the header, then whole rows, each reaching the file with one write (a killed
/// program leaves the file ending at a row boundary; nothing is buffered).
class thermo_writer {
public:
  /// Create (truncate) `path` and write the header.
  void create(const std::string& path) {
    file_.open(path, true);
    file_.write(thermo_header());
  }
  /// Append to an existing file (its header and rows already there).
  void append(const std::string& path) { file_.open(path, false); }
  void write(const thermo_sample& s) { file_.write(thermo_row(s)); }
  void close() noexcept { file_.close(); }
  [[nodiscard]] bool is_open() const noexcept { return file_.is_open(); }

private:
  io::line_file file_;
};

} // namespace gdem::run
