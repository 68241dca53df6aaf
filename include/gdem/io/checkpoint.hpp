// gdem/io/checkpoint.hpp — plain-text snapshot of particles and cell (write and validated read).
//
// Format (version 1), whitespace separated, '#' starts a comment line:
//   gdem_checkpoint 1
//   time <t> step <n>
//   cell <Lx> <xy> <xz> <Ly> <yz> <Lz>
//   particles <N>
//   <id> <diameter> <mass> <sx> <sy> <sz> <vx> <vy> <vz> <wx> <wy> <wz>     (N lines)
// s are reduced coordinates, v peculiar velocities, w angular velocities. Contact histories and
// the cell momentum are not stored (a restart starts them from zero). Reading checks every field
// and throws parameter_error("checkpoint", ...) naming the line.
#pragma once

#include "gdem/core/cell.hpp"
#include "gdem/core/particles.hpp"

#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>

namespace gdem::io {

template <scalar T>
struct checkpoint {
  particles<T> p;
  triclinic_cell<T> cell;
  T time = 0;
  std::uint64_t step = 0;
};

template <scalar T>
void write_checkpoint(const std::string& path, const particles<T>& p, const triclinic_cell<T>& c,
                      T time, std::uint64_t step) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream os(tmp);
    if (!os)
      throw std::runtime_error("cannot write checkpoint '" + tmp + "'");
    os << std::setprecision(17);
    os << "gdem_checkpoint 1\n";
    os << "time " << time << " step " << step << "\n";
    const mat3<T>& h = c.h();
    os << "cell " << h(0, 0) << ' ' << h(0, 1) << ' ' << h(0, 2) << ' ' << h(1, 1) << ' ' << h(1, 2)
       << ' ' << h(2, 2) << "\n";
    os << "particles " << p.size() << "\n";
    for (std::size_t i = 0; i < p.size(); ++i) {
      os << p.id[i] << ' ' << 2 * p.radius[i] << ' ' << p.mass[i];
      for (int k = 0; k < 3; ++k)
        os << ' ' << p.s[i][k];
      for (int k = 0; k < 3; ++k)
        os << ' ' << p.v[i][k];
      for (int k = 0; k < 3; ++k)
        os << ' ' << p.w[i][k];
      os << '\n';
    }
    if (!os)
      throw std::runtime_error("error writing checkpoint '" + tmp + "'");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error("cannot move checkpoint into place: '" + path + "'");
}

template <scalar T>
checkpoint<T> read_checkpoint(const std::string& path) {
  std::ifstream in(path);
  if (!in)
    throw parameter_error("checkpoint", "cannot open '" + path + "'");
  std::string line;
  std::size_t lineno = 0;
  auto next = [&](const char* what) {
    while (std::getline(in, line)) {
      ++lineno;
      if (!line.empty() && line[0] != '#')
        return;
    }
    throw parameter_error("checkpoint", path + ": unexpected end of file, expected " + what);
  };
  auto fail = [&](const std::string& what) {
    throw parameter_error("checkpoint", path + ":" + std::to_string(lineno) + ": " + what);
  };
  checkpoint<T> ck;
  next("header");
  {
    std::istringstream ss(line);
    std::string magic;
    int version = 0;
    if (!(ss >> magic >> version) || magic != "gdem_checkpoint" || version != 1)
      fail("not a gdem checkpoint version 1");
  }
  next("time line");
  {
    std::istringstream ss(line);
    std::string a, b;
    if (!(ss >> a >> ck.time >> b >> ck.step) || a != "time" || b != "step" ||
        !std::isfinite(ck.time))
      fail("expected 'time <t> step <n>'");
  }
  next("cell line");
  {
    std::istringstream ss(line);
    std::string a;
    mat3<T> h = mat3<T>::Zero();
    if (!(ss >> a >> h(0, 0) >> h(0, 1) >> h(0, 2) >> h(1, 1) >> h(1, 2) >> h(2, 2)) || a != "cell")
      fail("expected 'cell Lx xy xz Ly yz Lz'");
    if (!h.allFinite() || h(0, 0) <= 0 || h(1, 1) <= 0 || h(2, 2) <= 0)
      fail("cell lengths must be finite and > 0");
    ck.cell.reset(h);
  }
  next("particles line");
  std::size_t n = 0;
  {
    std::istringstream ss(line);
    std::string a;
    if (!(ss >> a >> n) || a != "particles" || n < 1)
      fail("expected 'particles <N>' with N >= 1");
  }
  std::vector<bool> seen(n, false);
  for (std::size_t i = 0; i < n; ++i) {
    next("particle line");
    std::istringstream ss(line);
    std::uint64_t id = 0;
    T d = 0, m = 0;
    vec3<T> s = vec3<T>::Zero(), v = vec3<T>::Zero(), w = vec3<T>::Zero();
    if (!(ss >> id >> d >> m >> s[0] >> s[1] >> s[2] >> v[0] >> v[1] >> v[2] >> w[0] >> w[1] >>
          w[2]))
      fail("expected 12 numbers: id diameter mass sx sy sz vx vy vz wx wy wz");
    if (id >= n || seen[id])
      fail("particle ids must be 0..N-1, each once");
    seen[id] = true;
    if (!(d > 0) || !(m > 0) || !std::isfinite(d) || !std::isfinite(m))
      fail("diameter and mass must be finite and > 0");
    if (!s.allFinite() || !v.allFinite() || !w.allFinite())
      fail("non-finite position or velocity");
    ck.p.add_with_mass(triclinic_cell<T>::wrap(s), d, m, v, w);
    ck.p.id.back() = static_cast<particle_id>(id);
  }
  return ck;
}

} // namespace gdem::io
