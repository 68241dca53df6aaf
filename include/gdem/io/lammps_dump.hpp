// gdem/io/lammps_dump.hpp — snapshots in LAMMPS's text dump format (dump custom), which OVITO,
// ParaView and LAMMPS's read_dump / rerun read.
//
// One frame:
//   ITEM: TIMESTEP / <step>
//   ITEM: NUMBER OF ATOMS / <N>
//   ITEM: BOX BOUNDS xy xz yz pp pp pp
//   xlo_bound xhi_bound xy / ylo_bound yhi_bound xz / zlo_bound zhi_bound yz
//   ITEM: ATOMS id type radius x y z vx vy vz fx fy fz omegax omegay omegaz
//   one line per particle (ids from 1, as LAMMPS counts; type 1)
// The cell H = [a b c] (upper triangular) is LAMMPS's triclinic box with origin 0: lx = H_xx,
// xy = H_xy, xz = H_xz, ly = H_yy, yz = H_yz, lz = H_zz, and the bounds are the box's
// bounding box (xlo_bound = min(0, xy, xz, xy + xz), ...), as LAMMPS writes them. Positions
// are x = H s in [0, H) of the reduced box; velocities are the peculiar ones v' (the affine flow
// L x removed, docs/theory.md §4); 17 significant digits.
//
// A contact-network frame (lammps_contact_frame) is a LAMMPS `dump local` frame in the same box:
//   ITEM: TIMESTEP / <step>
//   ITEM: NUMBER OF ENTRIES / <K>
//   ITEM: BOX BOUNDS xy xz yz pp pp pp / three bound lines as above
//   ITEM: ENTRIES id1 id2 bx by bz fnx fny fnz ftx fty ftz
//   one line per touching pair: LAMMPS ids (gdem id + 1), the branch vector r_1 - r_2 (minimum
//   image), the normal and tangential parts of the contact force on particle 1 (damping included).
#pragma once

#include "gdem/contact/history.hpp"
#include "gdem/core/cell.hpp"
#include "gdem/core/particles.hpp"
#include "gdem/integrate/detail/force_kernel.hpp"
#include "gdem/io/files.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace gdem::io {

namespace detail {

/// The BOX BOUNDS item of a frame in `cell`: its header line and three bound lines (header
/// comment).
template <scalar T>
std::string lammps_box_bounds(const triclinic_cell<T>& cell) {
  const mat3<T>& h = cell.h();
  const double lx = double(h(0, 0)), ly = double(h(1, 1)), lz = double(h(2, 2));
  const double xy = double(h(0, 1)), xz = double(h(0, 2)), yz = double(h(1, 2));
  const double xlo = std::min({0.0, xy, xz, xy + xz}), xhi = lx + std::max({0.0, xy, xz, xy + xz});
  const double ylo = std::min(0.0, yz), yhi = ly + std::max(0.0, yz);
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "ITEM: BOX BOUNDS xy xz yz pp pp pp\n%.17g %.17g %.17g\n%.17g %.17g %.17g\n"
                "%.17g %.17g %.17g\n",
                xlo, xhi, xy, ylo, yhi, xz, 0.0, lz, yz);
  return buf;
}

} // namespace detail

/// The frame of particles `p` in cell `cell` at `step`, as text (written with one call).
template <scalar T>
std::string lammps_dump_frame(const particles<T>& p, const triclinic_cell<T>& cell,
                              std::uint64_t step) {
  std::string out;
  char buf[512];
  std::snprintf(buf, sizeof buf, "ITEM: TIMESTEP\n%llu\nITEM: NUMBER OF ATOMS\n%zu\n",
                static_cast<unsigned long long>(step), p.size());
  out += buf;
  out += detail::lammps_box_bounds(cell);
  out += "ITEM: ATOMS id type radius x y z vx vy vz fx fy fz omegax omegay omegaz\n";
  for (std::size_t i = 0; i < p.size(); ++i) {
    const vec3<T> x = cell.to_real(p.s[i]);
    std::snprintf(buf, sizeof buf,
                  "%llu 1 %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g "
                  "%.17g\n",
                  static_cast<unsigned long long>(p.id[i]) + 1, double(p.radius[i]), double(x[0]),
                  double(x[1]), double(x[2]), double(p.v[i][0]), double(p.v[i][1]),
                  double(p.v[i][2]), double(p.f[i][0]), double(p.f[i][1]), double(p.f[i][2]),
                  double(p.w[i][0]), double(p.w[i][1]), double(p.w[i][2]));
    out += buf;
  }
  return out;
}

/// One touching pair of a contact-network frame.
template <scalar T>
struct contact_force {
  particle_id a = 0, b = 0;                   ///< particle ids
  vec3<T> branch = vec3<T>::Zero();           ///< r_a - r_b, minimum image
  vec3<T> normal_force = vec3<T>::Zero();     ///< normal part of the force on a
  vec3<T> tangential_force = vec3<T>::Zero(); ///< tangential part of the force on a
};

/// Every touching pair of `sim` (simulation::sample_contacts) with its force on the first
/// particle split into normal and tangential parts: the law evaluated on the pair as the
/// sampling pass sees it (affine velocity included), with the pair's history and without
/// advancing it. O(K log K) for K touching pairs.
template <class Sim>
std::vector<contact_force<typename Sim::scalar_type>> contact_forces(const Sim& sim) {
  using T = typename Sim::scalar_type;
  using Law = typename Sim::law_type;
  std::vector<typename Sim::contact_sample> raw;
  sim.sample_contacts(raw);
  const auto& p = sim.state();
  std::map<std::pair<particle_id, particle_id>, typename Law::history_type> springs;
  if constexpr (Law::has_history)
    for (const auto& h : sim.contact_histories())
      springs.emplace(std::pair{h.a, h.b}, h.h);
  const mat3<T> l = sim.ensemble().velocity_gradient();
  std::vector<contact_force<T>> out;
  out.reserve(raw.size());
  for (const auto& c : raw) {
    const particle_id a = p.id[c.i], b = p.id[c.j];
    auto h = contact_history<Law>::zero();
    if (const auto it = springs.find(a < b ? std::pair{a, b} : std::pair{b, a});
        it != springs.end())
      h = a < b ? it->second : Law::reversed(it->second);
    const auto g = gdem::detail::pair_geometry<Law::needs_spin, T>(p, c.i, c.j, c.branch,
                                                                   c.branch.norm(), l, true);
    const contact_result<T> r = sim.law().evaluate(g, h, T(0));
    const vec3<T> fn = r.force_i.dot(c.normal) * c.normal;
    out.push_back({a, b, c.branch, fn, vec3<T>(r.force_i - fn)});
  }
  return out;
}

/// The contact-network frame of `contacts` in `cell` at `step`, as text (LAMMPS dump local).
template <scalar T>
std::string lammps_contact_frame(const std::vector<contact_force<T>>& contacts,
                                 const triclinic_cell<T>& cell, std::uint64_t step) {
  std::string out;
  char buf[512];
  std::snprintf(buf, sizeof buf, "ITEM: TIMESTEP\n%llu\nITEM: NUMBER OF ENTRIES\n%zu\n",
                static_cast<unsigned long long>(step), contacts.size());
  out += buf;
  out += detail::lammps_box_bounds(cell);
  out += "ITEM: ENTRIES id1 id2 bx by bz fnx fny fnz ftx fty ftz\n";
  for (const auto& c : contacts) {
    std::snprintf(
        buf, sizeof buf, "%llu %llu %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n",
        static_cast<unsigned long long>(c.a) + 1, static_cast<unsigned long long>(c.b) + 1,
        double(c.branch[0]), double(c.branch[1]), double(c.branch[2]), double(c.normal_force[0]),
        double(c.normal_force[1]), double(c.normal_force[2]), double(c.tangential_force[0]),
        double(c.tangential_force[1]), double(c.tangential_force[2]));
    out += buf;
  }
  return out;
}

/// A dump file of whole frames (header comment).
class dump_writer {
public:
  /// Open `path`, emptied first when `truncate`, else appended to.
  void open(const std::string& path, bool truncate = true) { file_.open(path, truncate); }
  /// The frame of `sim`'s particles and cell at `step`.
  template <class Sim>
  void write(const Sim& sim, std::uint64_t step) {
    file_.write(lammps_dump_frame(sim.state(), sim.cell(), step));
  }
  void close() noexcept { file_.close(); }
  [[nodiscard]] bool is_open() const noexcept { return file_.is_open(); }

private:
  line_file file_;
};

} // namespace gdem::io
