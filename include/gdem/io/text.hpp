// gdem/io/text.hpp — number parsing shared by the text readers (checkpoint, LAMMPS data).
//
// read_real reads one whitespace-separated token as a finite real with std::from_chars, so every
// finite value the writers emit (17 significant digits or the shortest exact form, subnormals
// included) reads back to the same bits; a leading '+' is accepted, "inf", "nan" and out of range
// values are not.
#pragma once

#include "gdem/core/types.hpp"

#include <charconv>
#include <cmath>
#include <istream>
#include <string>
#include <system_error>

namespace gdem::io::detail {

/// One token of `ss` as a finite real into `out`; false, with `out` unchanged, otherwise.
template <scalar T>
bool read_real(std::istream& ss, T& out) {
  std::string t;
  if (!(ss >> t))
    return false;
  const std::size_t skip = t.size() > 1 && t[0] == '+' && t[1] != '-' && t[1] != '+' ? 1 : 0;
  T x = 0;
  const auto r = std::from_chars(t.data() + skip, t.data() + t.size(), x);
  if (r.ec != std::errc() || r.ptr != t.data() + t.size() || !std::isfinite(x))
    return false;
  out = x;
  return true;
}

} // namespace gdem::io::detail
