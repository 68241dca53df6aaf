// gdem/io/lammps_data.hpp — LAMMPS data file (atom_style sphere, triclinic box): write and read.
//
// Written form (LAMMPS read_data grammar; the first line is a title):
//   <title>
//   <N> atoms
//   1 atom types
//   0 <Lx> xlo xhi
//   0 <Ly> ylo yhi
//   0 <Lz> zlo zhi
//   <xy> <xz> <yz> xy xz yz
//   Atoms # sphere
//   <id> <type> <diameter> <density> <x> <y> <z> # gdem <sx> <sy> <sz> <mass>      (N lines)
//   Velocities
//   <id> <vx> <vy> <vz> <wx> <wy> <wz>                                             (N lines)
// LAMMPS ids are gdem ids + 1. The trailing comment (LAMMPS ignores it) carries the reduced
// coordinates and the mass with 17 significant digits, so gdem reads its own files back bitwise;
// it is used only while H s + lo reproduces x, y, z (to 1e-9 of the box), else x, y, z and the
// density are. Reading accepts LAMMPS's own files too: any box origin, an orthogonal box (no tilt
// line), image flags after z, '#' comments, blank lines, Atoms before or without Velocities.
// Particles come back in id order with ids 0..N-1. Every refusal is parameter_error("lammps_data",
// "FILE:LINE: ...").
#pragma once

#include "gdem/core/cell.hpp"
#include "gdem/core/particles.hpp"
#include "gdem/io/text.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <istream>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace gdem::io {

template <scalar T>
struct lammps_data {
  particles<T> p;
  triclinic_cell<T> cell;
  bool has_velocities = false; ///< false: v and w are zero
};

template <scalar T>
void write_lammps_data(std::ostream& os, const particles<T>& p, const triclinic_cell<T>& c) {
  const mat3<T>& h = c.h();
  os << std::setprecision(17);
  os << "LAMMPS data file written by gdem (atom_style sphere)\n\n";
  os << p.size() << " atoms\n1 atom types\n\n";
  os << "0 " << h(0, 0) << " xlo xhi\n0 " << h(1, 1) << " ylo yhi\n0 " << h(2, 2) << " zlo zhi\n";
  os << h(0, 1) << ' ' << h(0, 2) << ' ' << h(1, 2) << " xy xz yz\n\nAtoms # sphere\n\n";
  for (std::size_t i = 0; i < p.size(); ++i) {
    const T d = 2 * p.radius[i];
    const T density = p.mass[i] / (std::numbers::pi_v<T> * d * d * d / T(6));
    const vec3<T> r = h * p.s[i];
    os << std::uint64_t{p.id[i]} + 1 << " 1 " << d << ' ' << density << ' ' << r[0] << ' ' << r[1]
       << ' ' << r[2] << " # gdem " << p.s[i][0] << ' ' << p.s[i][1] << ' ' << p.s[i][2] << ' '
       << p.mass[i] << '\n';
  }
  os << "\nVelocities\n\n";
  for (std::size_t i = 0; i < p.size(); ++i)
    os << std::uint64_t{p.id[i]} + 1 << ' ' << p.v[i][0] << ' ' << p.v[i][1] << ' ' << p.v[i][2]
       << ' ' << p.w[i][0] << ' ' << p.w[i][1] << ' ' << p.w[i][2] << '\n';
}

/// Written to `path` + ".tmp" and renamed into place.
template <scalar T>
void write_lammps_data(const std::string& path, const particles<T>& p, const triclinic_cell<T>& c) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream os(tmp);
    if (!os)
      throw std::runtime_error("cannot write LAMMPS data file '" + tmp + "'");
    write_lammps_data(os, p, c);
    if (!os)
      throw std::runtime_error("error writing LAMMPS data file '" + tmp + "'");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error("cannot move LAMMPS data file into place: '" + path + "'");
}

namespace detail {

/// read_lammps_data's state: the stream, the current line (without its comment) and its number,
/// the header's fields, the atoms read so far by id, and one reader per part of the file.
template <scalar T>
class lammps_data_reader {
public:
  lammps_data_reader(std::istream& in, const std::string& name) : in_(in), name_(name) {}

  lammps_data<T> read() {
    if (!std::getline(in_, line_))
      fail("empty file, expected a title line");
    ++lineno_;
    bool more = next();
    while (more && !section_start())
      more = read_header_line();
    if (!have_n_)
      fail("no '<N> atoms' line before the sections");
    if (!have_len_[0] || !have_len_[1] || !have_len_[2])
      fail("the box needs xlo xhi, ylo yhi and zlo zhi lines");
    h_ << len_[0], xy_, xz_, 0, len_[1], yz_, 0, 0, len_[2];
    cell_ = triclinic_cell<T>(h_);
    while (more)
      more = read_section();
    if (!seen_atoms_)
      fail("no Atoms section");
    return assemble();
  }

private:
  struct row {
    T d = 0, density = 0;
    vec3<T> s = vec3<T>::Zero(), v = vec3<T>::Zero(), w = vec3<T>::Zero();
    T mass = 0; ///< > 0 when the gdem comment applies
    bool atom = false, vel = false;
  };
  static constexpr std::uint64_t max_n = std::numeric_limits<particle_id>::max();

  [[noreturn]] void fail(const std::string& what) const {
    throw parameter_error("lammps_data", name_ + ":" + std::to_string(lineno_) + ": " + what);
  }
  /// The next line with content: line_ without its comment, comment_ after the '#'.
  bool next() {
    while (std::getline(in_, line_)) {
      ++lineno_;
      comment_.clear();
      if (const auto hash = line_.find('#'); hash != std::string::npos) {
        comment_ = line_.substr(hash + 1);
        line_.erase(hash);
      }
      if (line_.find_first_not_of(" \t\r") != std::string::npos)
        return true;
    }
    return false;
  }
  static bool complete(std::istringstream& ss) {
    ss >> std::ws;
    return ss.eof();
  }
  /// A positive integer of at most `limit`, digits only.
  static bool count(std::istringstream& ss, std::uint64_t& out, std::uint64_t limit) {
    std::string t;
    if (!(ss >> t) || t.size() > 19 || t.find_first_not_of("0123456789") != std::string::npos)
      return false;
    out = std::stoull(t);
    return out >= 1 && out <= limit;
  }
  static bool finite(std::istringstream& ss, T& x) { return read_real(ss, x); }
  /// The words of line_ before `tail` when line_ ends with it (whitespace normalised).
  [[nodiscard]] std::optional<std::string> ends_with(const std::string& tail) const {
    std::istringstream ss(line_);
    std::string w, all;
    while (ss >> w)
      all += (all.empty() ? "" : " ") + w;
    if (all.size() < tail.size() || all.compare(all.size() - tail.size(), tail.size(), tail) != 0)
      return std::nullopt;
    return all.substr(0, all.size() - tail.size());
  }
  [[nodiscard]] bool section_start() const {
    std::istringstream first(line_);
    std::string word;
    first >> word;
    return word == "Atoms" || word == "Velocities";
  }

  /// One header line (counts, the box); returns whether another line follows.
  bool read_header_line() {
    if (const auto head = ends_with("atom types")) {
      std::istringstream ss(*head);
      std::uint64_t types = 0;
      if (!count(ss, types, max_n) || !complete(ss))
        fail("expected '<n> atom types' with n >= 1");
    } else if (const auto head = ends_with("atoms")) {
      std::istringstream ss(*head);
      if (have_n_ || !count(ss, n_, max_n) || !complete(ss))
        fail("expected '<N> atoms' once, with 1 <= N <= " + std::to_string(max_n));
      have_n_ = true;
    } else if (const auto head = ends_with("xy xz yz")) {
      std::istringstream ss(*head);
      if (have_tilt_ || !finite(ss, xy_) || !finite(ss, xz_) || !finite(ss, yz_) || !complete(ss))
        fail("expected '<xy> <xz> <yz> xy xz yz' once, finite");
      have_tilt_ = true;
    } else {
      bool matched = false;
      for (std::size_t k = 0; k < 3; ++k) {
        static const char* const keys[3] = {"xlo xhi", "ylo yhi", "zlo zhi"};
        const auto head = ends_with(keys[k]);
        if (!head)
          continue;
        std::istringstream ss(*head);
        T a = 0, b = 0;
        if (have_len_[k] || !finite(ss, a) || !finite(ss, b) || !complete(ss) || !(b > a) ||
            !std::isfinite(b - a))
          fail(std::string("expected '<lo> <hi> ") + keys[k] + "' once, with lo < hi");
        lo_[k] = a;
        len_[k] = b - a;
        have_len_[k] = true;
        matched = true;
      }
      if (!matched)
        fail("unsupported header line (atom_style sphere reads atoms, atom types, the box)");
    }
    return next();
  }

  /// The row of the id that starts `ss`, marked as given in this section.
  row& slot(std::istringstream& ss, bool row::*flag) {
    std::uint64_t id = 0;
    if (!count(ss, id, n_))
      fail("expected an atom id in 1.." + std::to_string(n_));
    row& r = rows_[id];
    if (r.*flag)
      fail("atom id " + std::to_string(id) + " given twice in this section");
    r.*flag = true;
    return r;
  }

  /// A section keyword line and its N lines; returns whether another line follows.
  bool read_section() {
    std::istringstream first(line_);
    std::string word;
    first >> word;
    const bool atoms = word == "Atoms";
    if (!atoms && word != "Velocities")
      fail("unsupported section '" + word + "' (atom_style sphere reads Atoms and Velocities)");
    if (!complete(first))
      fail("unexpected text after the section keyword");
    if (atoms) { // the Velocities keyword has no style comment
      std::istringstream style(comment_);
      std::string st;
      if ((style >> st) && st != "sphere")
        fail("the Atoms section is '" + st + "', gdem reads atom_style sphere");
    }
    if (atoms ? seen_atoms_ : seen_vel_)
      fail("section '" + word + "' given twice");
    (atoms ? seen_atoms_ : seen_vel_) = true;
    for (std::uint64_t i = 0; i < n_; ++i) {
      if (!next())
        fail("unexpected end of file in section '" + word + "' (" + std::to_string(i) + " of " +
             std::to_string(n_) + " lines)");
      if (atoms)
        read_atom();
      else
        read_velocity();
    }
    return next();
  }

  /// 'id type diameter density x y z [ix iy iz]' with the optional gdem comment.
  void read_atom() {
    std::istringstream ss(line_);
    row& r = slot(ss, &row::atom);
    std::uint64_t type = 0;
    vec3<T> x;
    if (!count(ss, type, max_n) || !finite(ss, r.d) || !finite(ss, r.density) ||
        !finite(ss, x[0]) || !finite(ss, x[1]) || !finite(ss, x[2]))
      fail("expected 'id type diameter density x y z [ix iy iz]'");
    long long img = 0;
    if (!complete(ss) && (!(ss >> img) || !(ss >> img) || !(ss >> img) || !complete(ss)))
      fail("expected 'id type diameter density x y z [ix iy iz]'");
    if (!(r.d > 0) || !(r.density > 0))
      fail("diameter and density must be > 0");
    const vec3<T> rel(x[0] - lo_[0], x[1] - lo_[1], x[2] - lo_[2]);
    r.s = triclinic_cell<T>::wrap(cell_.to_reduced(rel));
    if (!r.s.allFinite())
      fail("position outside any image of the box");
    std::istringstream gs(comment_);
    std::string tag;
    vec3<T> s;
    T m = 0;
    if ((gs >> tag) && tag == "gdem" && finite(gs, s[0]) && finite(gs, s[1]) && finite(gs, s[2]) &&
        finite(gs, m) && complete(gs) && m > 0 && (s.array() >= T(0)).all() &&
        (s.array() < T(1)).all() &&
        (h_ * s - rel).norm() <= T(1e-9) * (len_[0] + len_[1] + len_[2])) {
      r.s = s;
      r.mass = m;
    }
    // wrap() maps one period at most: a point further out is folded again.
    for (int k = 0; k < 3; ++k)
      r.s[k] = r.s[k] - std::floor(r.s[k]);
    for (int k = 0; k < 3; ++k)
      if (!(r.s[k] >= T(0) && r.s[k] < T(1)))
        r.s[k] = T(0);
  }

  /// 'id vx vy vz wx wy wz'.
  void read_velocity() {
    std::istringstream ss(line_);
    row& r = slot(ss, &row::vel);
    if (!finite(ss, r.v[0]) || !finite(ss, r.v[1]) || !finite(ss, r.v[2]) || !finite(ss, r.w[0]) ||
        !finite(ss, r.w[1]) || !finite(ss, r.w[2]) || !complete(ss))
      fail("expected 'id vx vy vz wx wy wz'");
  }

  /// The particles in id order (masses from the gdem comment or from the density).
  lammps_data<T> assemble() const {
    lammps_data<T> out{particles<T>{}, cell_, seen_vel_};
    for (const auto& kv : rows_) {
      const row& r = kv.second;
      const T m = r.mass > 0 ? r.mass : r.density * std::numbers::pi_v<T> * r.d * r.d * r.d / T(6);
      if (!(m > 0) || !std::isfinite(m))
        fail("an atom's mass (density * pi d^3 / 6) is not a finite positive number");
      out.p.add_with_mass(r.s, r.d, m, r.v, r.w);
    }
    return out;
  }

  std::istream& in_;
  const std::string& name_;
  std::string line_, comment_;
  std::size_t lineno_ = 0;
  std::uint64_t n_ = 0;
  bool have_n_ = false, have_tilt_ = false;
  std::array<bool, 3> have_len_{};
  std::array<T, 3> lo_{0, 0, 0}, len_{0, 0, 0};
  T xy_ = 0, xz_ = 0, yz_ = 0;
  mat3<T> h_ = mat3<T>::Identity();
  triclinic_cell<T> cell_;
  std::map<std::uint64_t, row> rows_; // by id, filled as lines come (the header's N is untrusted)
  bool seen_atoms_ = false, seen_vel_ = false;
};

} // namespace detail

/// `name` is the file name used in messages.
template <scalar T>
lammps_data<T> read_lammps_data(std::istream& in, const std::string& name) {
  return detail::lammps_data_reader<T>(in, name).read();
}

template <scalar T>
lammps_data<T> read_lammps_data(const std::string& path) {
  std::ifstream in(path);
  if (!in)
    throw parameter_error("lammps_data", "cannot open '" + path + "'");
  return read_lammps_data<T>(in, path);
}

} // namespace gdem::io
