// LAMMPS data files (io/lammps_data.hpp): gdem's own files come back bitwise, LAMMPS's own forms
// (origin, image flags, no tilt, no velocities) are read, and bad files are refused by line.
#include "support/support.hpp"

#include <gdem/gdem.hpp>
#include <gdem/io/lammps_data.hpp>

#include <doctest/doctest.h>

#include <cstring>
#include <limits>
#include <sstream>
#include <string>

namespace {

using T = double;
using vec3 = gdem::vec3<double>;

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

std::string refusal(const std::string& text) {
  std::istringstream in(text);
  try {
    (void)gdem::io::read_lammps_data<T>(in, "bad.data");
  } catch (const gdem::parameter_error& e) {
    return e.what();
  }
  return "";
}

const char* const header = "title\n\n2 atoms\n1 atom types\n0 2 xlo xhi\n0 2 ylo yhi\n"
                           "0 2 zlo zhi\n0.5 0 0 xy xz yz\n\nAtoms # sphere\n\n";

} // namespace

TEST_CASE("a LAMMPS data file written by gdem reads back bitwise") {
  auto [p, c] = gdem_test::gas(60, 0.3, 0.7, 11);
  gdem::mat3<T> h = c.h();
  h(0, 1) = 0.31 * h(0, 0);
  h(0, 2) = -0.17 * h(0, 0);
  h(1, 2) = 0.23 * h(1, 1);
  c.reset(h);
  for (std::size_t i = 0; i < p.size(); ++i)
    p.w[i] = vec3(0.1 * double(i), -0.3, 1.0 / double(i + 1));
  // Subnormal, signed-zero and huge velocities (read with from_chars) come back too.
  p.v[0] = vec3(std::numeric_limits<double>::denorm_min(), -0.0, 1e308);
  p.w[1] = vec3(-2.2250738585072009e-308, -1e308, -0.0);
  std::stringstream ss;
  gdem::io::write_lammps_data(ss, p, c);
  const auto back = gdem::io::read_lammps_data<T>(ss, "round.data");
  CHECK(back.has_velocities);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      CHECK(same_bits(back.cell.h()(i, j), c.h()(i, j)));
  REQUIRE(back.p.size() == p.size());
  bool same = true;
  for (std::size_t i = 0; i < p.size(); ++i) {
    same = same && back.p.id[i] == p.id[i] && same_bits(back.p.radius[i], p.radius[i]) &&
           same_bits(back.p.mass[i], p.mass[i]) && same_bits(back.p.inertia[i], p.inertia[i]);
    for (int k = 0; k < 3; ++k)
      same = same && same_bits(back.p.s[i][k], p.s[i][k]) && same_bits(back.p.v[i][k], p.v[i][k]) &&
             same_bits(back.p.w[i][k], p.w[i][k]);
  }
  CHECK(same);
}

TEST_CASE("LAMMPS's own data files: origin, image flags, no tilt, no velocities") {
  std::istringstream in("LAMMPS data file via write_data\n\n2 atoms\n1 atom types\n\n"
                        "-1 3 xlo xhi\n-2 2 ylo yhi\n0 4 zlo zhi\n\nAtoms # sphere\n\n"
                        "2 1 0.5 2.0 -1 -2 3 0 0 1\n1 1 1 1 1 0 1 0 0 0   # a comment\n");
  const auto d = gdem::io::read_lammps_data<T>(in, "lmp.data");
  CHECK_FALSE(d.has_velocities);
  REQUIRE(d.p.size() == 2);
  CHECK(d.cell.h()(0, 0) == 4.0);
  CHECK(d.cell.h()(0, 1) == 0.0);
  CHECK(d.p.s[0].isApprox(vec3(0.5, 0.5, 0.25))); // id 1
  CHECK(d.p.s[1].isApprox(vec3(0.0, 0.0, 0.75))); // id 2 at the origin corner
  CHECK(d.p.radius[1] == 0.25);
  CHECK(d.p.mass[1] == doctest::Approx(2.0 * std::numbers::pi * 0.125 / 6.0));
  CHECK(d.p.v[0].isZero());
}

TEST_CASE("a corrupt or truncated LAMMPS data file is refused with FILE:LINE") {
  const std::string ok = std::string(header) + "1 1 1 1 0 0 0\n2 1 1 1 1 1 1\n";
  CHECK(refusal(ok).empty());
  CHECK(refusal(std::string(header) + "1 1 1 1 0 0 0\n") ==
        "lammps_data: bad.data:12: unexpected end of file in section 'Atoms' (1 of 2 lines)");
  CHECK(refusal(std::string(header) + "1 1 1 1 0 0 0\n1 1 1 1 1 1 1\n") ==
        "lammps_data: bad.data:13: atom id 1 given twice in this section");
  CHECK(refusal(std::string(header) + "1 1 1 1 0 0 0\n3 1 1 1 1 1 1\n") ==
        "lammps_data: bad.data:13: expected an atom id in 1..2");
  CHECK(refusal(std::string(header) + "1 1 1 1 0 0 0\n2 1 -1 1 1 1 1\n") ==
        "lammps_data: bad.data:13: diameter and density must be > 0");
  CHECK(refusal(std::string(header) + "1 1 1 1 0 0 0\n2 1 1 1 1 nan 1\n") ==
        "lammps_data: bad.data:13: expected 'id type diameter density x y z [ix iy iz]'");
  CHECK(refusal(std::string(header) + "1 1 1 1 0 0 0\n2 1 1 1 1 1 1 0 0\n") ==
        "lammps_data: bad.data:13: expected 'id type diameter density x y z [ix iy iz]'");
  CHECK(refusal("title\n\n-2 atoms\n") ==
        "lammps_data: bad.data:3: expected '<N> atoms' once, with 1 <= N <= 4294967295");
  CHECK(refusal("title\n2 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n0 0 zlo zhi\n") ==
        "lammps_data: bad.data:5: expected '<lo> <hi> zlo zhi' once, with lo < hi");
  CHECK(refusal("title\n2 atoms\n3 bonds\n") ==
        "lammps_data: bad.data:3: unsupported header line (atom_style sphere reads atoms, atom "
        "types, the box)");
  CHECK(refusal(std::string(header) + "1 1 1 1 0 0 0\n2 1 1 1 1 1 1\nMasses\n\n1 1\n") ==
        "lammps_data: bad.data:14: unsupported section 'Masses' (atom_style sphere reads Atoms "
        "and Velocities)");
  CHECK(refusal("title\n2 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\nAtoms # atomic\n") ==
        "lammps_data: bad.data:6: the Atoms section is 'atomic', gdem reads atom_style sphere");
  CHECK(refusal("") == "lammps_data: bad.data:0: empty file, expected a title line");
}
