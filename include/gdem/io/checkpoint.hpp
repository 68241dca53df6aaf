// gdem/io/checkpoint.hpp — plain-text snapshot of a simulation (write and validated read).
//
// Format (version 4), whitespace separated, '#' starts a comment line:
//   gdem_checkpoint 4
//   time <t> step <n>
//   phase <preparation|production> <steps in the phase> <step target> <time offset>  (optional)
//   cell <Lx> <xy> <xz> <Ly> <yz> <Lz>
//   cell_momentum <P00> <P01> <P02> <P11> <P12> <P22>                      (optional)
//   deformation <F00> <F01> <F02> <F10> ... <F22>                          (optional, row-major)
//   particles <N>
//   <id> <diameter> <mass> <sx> <sy> <sz> <vx> <vy> <vz> <wx> <wy> <wz>     (N lines, slot order)
//   contacts <K>                                              (required, K = 0 when none)
//   <id_a> <id_b> <ux> <uy> <uz>                                             (K lines)
//   continuation <M>                                                        (optional)
//   table <key> <real|int|name> <rows> <cols>, then <rows> lines of <cols> values (M times)
//   end
// The phase line is the driver's place in its protocol (gdem-run resumes a preparation or a
// production from it; the target is the preparation's compression steps, else 0; the time
// offset is the time the driver adds to the simulation's); the deformation line is the
// continuous deformation gradient the driver reports at that state. s are reduced coordinates
// in [0, 1), v peculiar velocities, w angular velocities; the cell momentum is the
// upper-triangular P_g of the stress-controlled ensembles (docs/theory.md §4); a contact line is
// the tangential spring u of the pair (id_a < id_b) as id_a sees it (docs/theory.md §2).
// Numbers are written with 17 significant digits (the continuation's in their shortest exact
// form), so a double survives the round trip exactly.
//
// The continuation block is what the next step reads beyond the particles and the cell
// (detail::continuation: forces, torques, stress, the pair list in its order with its
// histories, the neighbour strategy's build reference, counters): resume() from a checkpoint
// with it continues bitwise as the saved run would have at the same thread count. Without it
// (versions 1 to 3, or write_checkpoint of bare particles) a restart is approximate: the list
// is rebuilt and the forces recomputed (simulation::set_contact_histories). Versions 1 (no cell
// momentum, no contacts), 2 (optional contacts, no phase) and 3 (no continuation, no end line)
// are still read. Reading checks every field and throws parameter_error("checkpoint", ...)
// naming the file and line (a file cut anywhere is refused: version 4 ends with "end", version
// 3 with its contacts section). Files are written to <path>.tmp and renamed, so an interrupted
// write never replaces a good checkpoint.
//
// make_checkpoint(sim, time, step) captures a simulation; resume(sim, ck) continues a
// simulation built from ck.p and ck.cell. Particle ids must be 0..N-1 (as particles::add and
// random_packing give them, and as reordering keeps them) for a file to be read back.
#pragma once

#include "gdem/contact/history.hpp"
#include "gdem/core/cell.hpp"
#include "gdem/core/particles.hpp"
#include "gdem/core/state_record.hpp"
#include "gdem/ensemble/concepts.hpp"
#include "gdem/io/text.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace gdem::io {

namespace detail {

template <scalar T>
void write_continuation(std::ostream& os, const state_record<T>& rec) {
  using kind = typename state_record<T>::kind;
  os << "continuation " << rec.tables.size() << "\n";
  for (const auto& t : rec.tables) {
    os << "table " << t.key << ' '
       << (t.k == kind::real      ? "real"
           : t.k == kind::integer ? "int"
                                  : "name")
       << ' ' << t.rows << ' ' << t.cols << "\n";
    if (t.k == kind::name) {
      os << t.text << "\n";
      continue;
    }
    std::string line;
    for (std::size_t r = 0; r < t.rows; ++r) {
      line.clear();
      for (std::size_t c = 0; c < t.cols; ++c) {
        if (c > 0)
          line += ' ';
        const std::size_t q = r * t.cols + c;
        line += t.k == kind::real ? state_record<T>::format(t.reals[q]) : std::to_string(t.ints[q]);
      }
      os << line << '\n';
    }
  }
}

/// Split a line into whitespace-separated tokens.
inline std::vector<std::string> tokens(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream ss(line);
  std::string t;
  while (ss >> t)
    out.push_back(t);
  return out;
}

/// The tables of a continuation block of `m` tables; `next(what)` reads the next line into
/// `line`, `fail(what)` throws at the current line, `lineno` is the current line's number.
template <scalar T, class Next, class Fail>
state_record<T> read_continuation(std::size_t m, const std::string& path, const std::string& line,
                                  const std::size_t& lineno, Next&& next, Fail&& fail) {
  using kind = typename state_record<T>::kind;
  state_record<T> rec;
  rec.source = path;
  for (std::size_t q = 0; q < m; ++q) {
    next("continuation table");
    const std::vector<std::string> head = tokens(line);
    typename state_record<T>::table t;
    std::uint64_t rows = 0, cols = 0;
    if (head.size() != 5 || head[0] != "table" || !state_record<T>::parse(head[3], rows) ||
        !state_record<T>::parse(head[4], cols) ||
        (head[2] != "real" && head[2] != "int" && head[2] != "name") || cols > 64 ||
        rows > (std::uint64_t(1) << 40))
      fail("expected 'table <key> <real|int|name> <rows> <cols>'");
    t.key = head[1];
    t.k = head[2] == "real" ? kind::real : head[2] == "int" ? kind::integer : kind::name;
    t.rows = static_cast<std::size_t>(rows);
    t.cols = static_cast<std::size_t>(cols);
    t.line = lineno;
    if (t.k == kind::name) {
      next("continuation name");
      const std::vector<std::string> v = tokens(line);
      if (t.rows != 1 || t.cols != 1 || v.size() != 1)
        fail("expected one name for table '" + t.key + "'");
      t.text = v[0];
      rec.tables.push_back(std::move(t));
      continue;
    }
    (t.k == kind::real ? t.reals.reserve(t.rows * t.cols) : t.ints.reserve(t.rows * t.cols));
    for (std::size_t r = 0; r < t.rows; ++r) {
      next("continuation row");
      const std::vector<std::string> v = tokens(line);
      if (v.size() != t.cols)
        fail("table '" + t.key + "': expected " + std::to_string(t.cols) + " values");
      for (const std::string& x : v) {
        T d = 0;
        std::uint64_t u = 0;
        if (t.k == kind::real ? !state_record<T>::parse(x, d) || !std::isfinite(d)
                              : !state_record<T>::parse(x, u))
          fail("table '" + t.key + "': '" + x + "' is not " +
               (t.k == kind::real ? "a finite real" : "an unsigned integer"));
        if (t.k == kind::real)
          t.reals.push_back(d);
        else
          t.ints.push_back(u);
      }
    }
    rec.tables.push_back(std::move(t));
  }
  return rec;
}

} // namespace detail

template <scalar T>
struct checkpoint {
  particles<T> p;
  triclinic_cell<T> cell;
  T time = 0;
  std::uint64_t step = 0;
  // Version 2. The initialisers keep `checkpoint<T>{p, cell, time, step}` (version-1 code)
  // free of missing-initialiser warnings.
  std::optional<mat3<T>> cell_momentum = std::nullopt; ///< P_g (upper triangle), stress ensembles
  std::vector<id_history<vec3<T>>> contacts = {}; ///< tangential springs by particle id (a < b)
  // Version 3.
  struct run_phase {
    std::string name; ///< "preparation" or "production"
    std::uint64_t steps = 0, target = 0;
    T time_offset = 0; ///< version 4
  };
  std::optional<run_phase> phase = std::nullopt;
  std::optional<mat3<T>> deformation = std::nullopt;
  // Version 4: the exact continuation state (simulation::save_continuation).
  std::optional<state_record<T>> continuation = std::nullopt;
};

template <scalar T>
void write_checkpoint(const std::string& path, const checkpoint<T>& ck) {
  const std::string tmp = path + ".tmp";
  const particles<T>& p = ck.p;
  {
    std::ofstream os(tmp);
    if (!os)
      throw std::runtime_error("cannot write checkpoint '" + tmp + "'");
    os << std::setprecision(17);
    os << "gdem_checkpoint 4\n";
    os << "time " << ck.time << " step " << ck.step << "\n";
    if (ck.phase)
      os << "phase " << ck.phase->name << ' ' << ck.phase->steps << ' ' << ck.phase->target << ' '
         << ck.phase->time_offset << "\n";
    const mat3<T>& h = ck.cell.h();
    os << "cell " << h(0, 0) << ' ' << h(0, 1) << ' ' << h(0, 2) << ' ' << h(1, 1) << ' ' << h(1, 2)
       << ' ' << h(2, 2) << "\n";
    if (ck.cell_momentum) {
      const mat3<T>& g = *ck.cell_momentum;
      os << "cell_momentum " << g(0, 0) << ' ' << g(0, 1) << ' ' << g(0, 2) << ' ' << g(1, 1) << ' '
         << g(1, 2) << ' ' << g(2, 2) << "\n";
    }
    if (ck.deformation) {
      os << "deformation";
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          os << ' ' << (*ck.deformation)(i, j);
      os << "\n";
    }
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
    os << "contacts " << ck.contacts.size() << "\n";
    for (const auto& c : ck.contacts)
      os << c.a << ' ' << c.b << ' ' << c.h[0] << ' ' << c.h[1] << ' ' << c.h[2] << '\n';
    if (ck.continuation)
      detail::write_continuation(os, *ck.continuation);
    os << "end\n";
    if (!os)
      throw std::runtime_error("error writing checkpoint '" + tmp + "'");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error("cannot move checkpoint into place: '" + path + "'");
}

/// Particles and cell only (no cell momentum, no springs).
template <scalar T>
void write_checkpoint(const std::string& path, const particles<T>& p, const triclinic_cell<T>& c,
                      T time, std::uint64_t step) {
  write_checkpoint(
      path,
      checkpoint<T>{p, c, time, step, std::nullopt, {}, std::nullopt, std::nullopt, std::nullopt});
}

namespace detail {

/// read_checkpoint's state: the file, the current line and its number, and one reader per
/// section. Every refusal is parameter_error("checkpoint", "FILE:LINE: ...").
template <scalar T>
class checkpoint_reader {
public:
  explicit checkpoint_reader(const std::string& path) : path_(path), in_(path) {
    if (!in_)
      throw parameter_error("checkpoint", "cannot open '" + path + "'");
  }

  checkpoint<T> read() {
    next("header");
    read_header();
    next("time line");
    read_time();
    next("cell line");
    if (version_ >= 3 && line_.rfind("phase", 0) == 0) {
      read_phase();
      next("cell line");
    }
    read_cell();
    next("particles line");
    if (version_ >= 2 && line_.rfind("cell_momentum", 0) == 0) {
      mat3<T> g;
      if (!upper("cell_momentum", g))
        fail("expected 'cell_momentum P00 P01 P02 P11 P12 P22' (finite numbers)");
      ck_.cell_momentum = g;
      next("particles line");
    }
    if (version_ >= 3 && line_.rfind("deformation", 0) == 0) {
      read_deformation();
      next("particles line");
    }
    read_particles();
    if (version_ >= 2)
      read_tail();
    return std::move(ck_);
  }

private:
  /// The next line that is not a comment into line_ (`what`: what the end of file lacks).
  void next(const char* what) {
    while (std::getline(in_, line_)) {
      ++lineno_;
      if (!line_.empty() && line_[0] != '#')
        return;
    }
    throw parameter_error("checkpoint", path_ + ":" + std::to_string(lineno_) +
                                            ": unexpected end of file, expected " + what);
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw parameter_error("checkpoint", path_ + ":" + std::to_string(lineno_) + ": " + what);
  }
  /// A line is read whole: nothing may follow its fields.
  static bool complete(std::istringstream& ss) {
    ss >> std::ws;
    return ss.eof();
  }
  /// A count: digits only (no sign), at most `limit`.
  static bool count(std::istringstream& ss, std::size_t& out, std::uint64_t limit) {
    std::string t;
    if (!(ss >> t) || t.empty() || t.size() > 19 ||
        t.find_first_not_of("0123456789") != std::string::npos)
      return false;
    const std::uint64_t v = std::stoull(t);
    out = static_cast<std::size_t>(v);
    return v <= limit;
  }
  /// "<keyword> m00 m01 m02 m11 m12 m22" (an upper-triangular matrix, finite) and nothing else.
  bool upper(const char* keyword, mat3<T>& m) const {
    std::istringstream ss(line_);
    std::string a;
    m.setZero();
    return (ss >> a) && a == keyword && read_real(ss, m(0, 0)) && read_real(ss, m(0, 1)) &&
           read_real(ss, m(0, 2)) && read_real(ss, m(1, 1)) && read_real(ss, m(1, 2)) &&
           read_real(ss, m(2, 2)) && complete(ss);
  }

  void read_header() {
    std::istringstream ss(line_);
    std::string magic;
    int version = 0;
    if (!(ss >> magic >> version) || magic != "gdem_checkpoint" || version < 1 || version > 4 ||
        !complete(ss))
      fail("not a gdem checkpoint of version 1 to 4");
    version_ = version;
  }

  void read_time() {
    std::istringstream ss(line_);
    std::string a, b;
    std::size_t step = 0;
    if (!(ss >> a) || a != "time" || !read_real(ss, ck_.time) || !(ss >> b) || b != "step" ||
        !count(ss, step, std::numeric_limits<std::uint64_t>::max()) || !complete(ss))
      fail("expected 'time <t> step <n>' with t finite and n a count of digits");
    ck_.step = step;
  }

  void read_phase() {
    std::istringstream ss(line_);
    std::string a;
    typename checkpoint<T>::run_phase ph;
    std::size_t steps = 0, target = 0;
    const std::uint64_t big = std::numeric_limits<std::uint64_t>::max() / 2;
    if (!(ss >> a >> ph.name) || a != "phase" ||
        (ph.name != "preparation" && ph.name != "production") || !count(ss, steps, big) ||
        !count(ss, target, big) || steps > ck_.step)
      fail("expected 'phase <preparation|production> <steps> <target>' with steps <= step");
    if (version_ >= 4 && !complete(ss) && !read_real(ss, ph.time_offset))
      fail("expected a finite time offset after the phase's target");
    if (!complete(ss))
      fail("expected nothing after the phase line's fields");
    ph.steps = steps;
    ph.target = target;
    ck_.phase = ph;
  }

  void read_cell() {
    mat3<T> h;
    if (!upper("cell", h))
      fail("expected 'cell Lx xy xz Ly yz Lz' (finite numbers)");
    if (h(0, 0) <= 0 || h(1, 1) <= 0 || h(2, 2) <= 0)
      fail("cell lengths must be finite and > 0");
    ck_.cell.reset(h);
  }

  void read_deformation() {
    std::istringstream ss(line_);
    std::string a;
    mat3<T> f;
    bool ok = (ss >> a) && a == "deformation";
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        ok = ok && read_real(ss, f(i, j));
    if (!ok || !complete(ss))
      fail("expected 'deformation' and 9 finite numbers");
    ck_.deformation = f;
  }

  /// The particles line and its N particle lines.
  void read_particles() {
    {
      std::istringstream ss(line_);
      std::string a;
      if (!(ss >> a) || a != "particles" ||
          !count(ss, n_, std::numeric_limits<particle_id>::max()) || n_ < 1 || !complete(ss))
        fail("expected 'particles <N>' with 1 <= N <= " +
             std::to_string(std::numeric_limits<particle_id>::max()));
    }
    std::vector<bool> seen(n_, false);
    for (std::size_t i = 0; i < n_; ++i) {
      next("particle line");
      std::istringstream ss(line_);
      std::size_t id = 0;
      T d = 0, m = 0;
      vec3<T> s = vec3<T>::Zero(), v = vec3<T>::Zero(), w = vec3<T>::Zero();
      bool ok = count(ss, id, std::numeric_limits<std::uint64_t>::max()) && read_real(ss, d) &&
                read_real(ss, m);
      for (vec3<T>* x : {&s, &v, &w})
        for (int k = 0; k < 3; ++k)
          ok = ok && read_real(ss, (*x)[k]);
      if (!ok || !complete(ss))
        fail("expected 12 finite numbers: id diameter mass sx sy sz vx vy vz wx wy wz");
      if (id >= n_ || seen[id])
        fail("particle ids must be 0..N-1, each once");
      seen[id] = true;
      if (!(d > 0) || !(m > 0))
        fail("diameter and mass must be finite and > 0");
      if ((s.array() < T(0)).any() || (s.array() >= T(1)).any())
        fail("reduced coordinates must lie in [0, 1)");
      ck_.p.add_with_mass(s, d, m, v, w);
      ck_.p.id.back() = static_cast<particle_id>(id);
    }
  }

  /// The contacts section (version 2 on), then (version 4) the continuation block and "end".
  void read_tail() {
    bool contacts_seen = false, ended = false;
    while (std::getline(in_, line_)) {
      ++lineno_;
      if (line_.empty() || line_[0] == '#' || line_.find_first_not_of(" \t\r") == std::string::npos)
        continue;
      std::istringstream ss(line_);
      std::string a;
      std::size_t k = 0;
      if (ended)
        fail("nothing may follow 'end'");
      ss >> a;
      const bool v4 = version_ >= 4 && contacts_seen;
      if (v4 && a == "continuation" && !ck_.continuation) {
        if (!count(ss, k, 4096) || !complete(ss))
          fail("expected 'continuation <M>'");
        ck_.continuation = read_continuation<T>(
            k, path_, line_, lineno_, [this](const char* what) { next(what); },
            [this](const std::string& what) { fail(what); });
        continue;
      }
      if (v4 && a == "end" && complete(ss)) {
        ended = true;
        continue;
      }
      if (contacts_seen || a != "contacts")
        fail(v4              ? "expected 'continuation <M>' or 'end'"
             : version_ >= 4 ? "expected 'contacts <K>'"
                             : "expected 'contacts <K>' or the end of the file");
      contacts_seen = true;
      const std::uint64_t pairs = std::uint64_t(n_) * (n_ - 1) / 2;
      if (!count(ss, k, pairs) || !complete(ss))
        fail("expected 'contacts <K>' with 0 <= K <= N (N - 1) / 2 = " + std::to_string(pairs));
      read_contacts(k);
    }
    if (version_ >= 3 && !contacts_seen)
      fail("unexpected end of file, expected 'contacts <K>'");
    if (version_ >= 4 && !ended)
      fail("unexpected end of file, expected 'end'");
  }

  /// K contact lines, then the check that no pair appears twice.
  void read_contacts(std::size_t k) {
    std::vector<std::size_t> where; // line of each contact, for the duplicate check
    for (std::size_t c = 0; c < k; ++c) {
      next("contact line");
      std::istringstream cs(line_);
      std::size_t ia = 0, ib = 0;
      vec3<T> u = vec3<T>::Zero();
      const std::uint64_t any = std::numeric_limits<std::uint64_t>::max();
      if (!count(cs, ia, any) || !count(cs, ib, any) || !read_real(cs, u[0]) ||
          !read_real(cs, u[1]) || !read_real(cs, u[2]) || !complete(cs))
        fail("expected 5 numbers: id_a id_b ux uy uz (the spring finite)");
      if (!(ia < ib) || ib >= n_)
        fail("contact ids must satisfy id_a < id_b < N = " + std::to_string(n_));
      ck_.contacts.push_back({static_cast<particle_id>(ia), static_cast<particle_id>(ib), u});
      where.push_back(lineno_);
    }
    std::vector<std::size_t> order(k);
    for (std::size_t c = 0; c < k; ++c)
      order[c] = c;
    std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
      const auto &cx = ck_.contacts[x], &cy = ck_.contacts[y];
      return cx.a != cy.a ? cx.a < cy.a : cx.b != cy.b ? cx.b < cy.b : x < y;
    });
    for (std::size_t c = 1; c < k; ++c) {
      const auto &x = ck_.contacts[order[c - 1]], &y = ck_.contacts[order[c]];
      if (x.a == y.a && x.b == y.b) {
        lineno_ = where[order[c]];
        fail("contact " + std::to_string(y.a) + " " + std::to_string(y.b) +
             " appears twice (first at line " + std::to_string(where[order[c - 1]]) + ")");
      }
    }
  }

  std::string path_;
  std::ifstream in_;
  std::string line_;
  std::size_t lineno_ = 0;
  int version_ = 0;
  std::size_t n_ = 0; ///< particles
  checkpoint<T> ck_;
};

} // namespace detail

template <scalar T>
checkpoint<T> read_checkpoint(const std::string& path) {
  return detail::checkpoint_reader<T>(path).read();
}

/// The checkpoint of a simulation's current state: particles, cell, the cell momentum of a
/// stress-controlled ensemble, the active tangential springs (vector histories) and the exact
/// continuation state.
template <class Sim>
checkpoint<typename Sim::scalar_type>
make_checkpoint(const Sim& sim, typename Sim::scalar_type time, std::uint64_t step) {
  using T = typename Sim::scalar_type;
  using H = typename Sim::law_type::history_type;
  checkpoint<T> ck{sim.state(), sim.cell(),   time,         step,        std::nullopt,
                   {},          std::nullopt, std::nullopt, std::nullopt};
  if constexpr (has_cell_momentum<typename Sim::ensemble_type>)
    ck.cell_momentum = mat3<T>(sim.ensemble().cell_momentum());
  if constexpr (std::same_as<H, vec3<T>>)
    ck.contacts = sim.contact_histories();
  ck.continuation.emplace();
  sim.save_continuation(*ck.continuation);
  return ck;
}

/// What resume() restored.
struct resumed {
  bool exact = false;         ///< the continuation block: bitwise the saved run's next steps
  bool cell_momentum = false; ///< the ensemble took the checkpoint's cell momentum
  std::size_t contacts = 0;   ///< pairs holding a spring afterwards
};

/// Continue `sim`, built from ck.p and ck.cell. With a continuation block: exactly
/// (simulation::load_continuation; parameter_error naming the file, line and key when it is
/// another run's). Without (versions 1 to 3): the checkpoint's cell momentum (when both the
/// ensemble and the file have one) and springs (vector histories), and forces recomputed
/// without advancing the springs (simulation::set_contact_histories: approximate).
/// `use_continuation` false: the approximate restart also when the file has a continuation
/// (another run's, e.g. another law or strategy).
template <class Sim>
resumed resume(Sim& sim, const checkpoint<typename Sim::scalar_type>& ck,
               bool use_continuation = true) {
  using T = typename Sim::scalar_type;
  using H = typename Sim::law_type::history_type;
  resumed r;
  if (ck.continuation && use_continuation) {
    sim.load_continuation(ck.p, ck.cell, *ck.continuation);
    r.exact = true;
    r.cell_momentum = has_cell_momentum<typename Sim::ensemble_type>;
    r.contacts = sim.history().active_count();
    return r;
  }
  if constexpr (has_cell_momentum<typename Sim::ensemble_type>) {
    if (ck.cell_momentum) {
      sim.ensemble().set_cell_momentum(*ck.cell_momentum);
      r.cell_momentum = true;
    }
  }
  if constexpr (std::same_as<H, vec3<T>>)
    r.contacts = sim.set_contact_histories(ck.contacts);
  else // no springs to give, but the forces' damping terms see the cell momentum's L
    sim.set_contact_histories({});
  return r;
}

} // namespace gdem::io
