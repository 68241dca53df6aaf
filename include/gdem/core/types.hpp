// gdem/core/types.hpp — scalar, vector and matrix types used throughout gdem.
//
// The scalar type is a template parameter everywhere (double by default; float compiles).
// Vectors and tensors are Eigen fixed-size objects: a 3-vector is `vec3<T>`, a 3x3 tensor
// `mat3<T>`. Tensor index convention (docs/theory.md §4): L_ij = dv_i / dx_j, so the velocity
// field is v = L x.
#pragma once

#include "gdem/detail/hardware.hpp"

#include <Eigen/Core>
#include <Eigen/Dense>
#include <cfloat>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace gdem {

template <class T = double>
using vec3 = Eigen::Matrix<T, 3, 1>;
template <class T = double>
using mat3 = Eigen::Matrix<T, 3, 3>;

/// Integer 3x3 matrix: the unimodular change of basis accumulated by cell flips.
using int_mat3 = Eigen::Matrix<long long, 3, 3>;

/// Particle identifier: stable across reordering, the key of contact histories.
using particle_id = std::uint32_t;

template <class T>
concept scalar = std::floating_point<T>;

/// Raised for invalid user input: the message names the parameter and its allowed range.
class parameter_error : public std::invalid_argument {
public:
  parameter_error(const std::string& name, const std::string& what)
      : std::invalid_argument(name + ": " + what), name_(name) {}
  [[nodiscard]] const std::string& parameter() const noexcept { return name_; }

private:
  std::string name_;
};

/// Raised when a run cannot continue (divergence, cell collapse, runaway flow). The simulation
/// state is left at its last good step; the message is the diagnosis.
class simulation_error : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

namespace detail {
/// v.assign(n, x), with room to spare when v must grow (std::vector::assign grows to exactly n):
/// buffers whose sizes fluctuate with the pair list stop allocating once they have grown.
template <class Vector, class X>
void assign_grow(Vector& v, std::size_t n, X x) { // x by value: it may be an element of v
  if (n > v.capacity()) {
    v.clear();
    v.reserve(n + n / 4 + 16);
  }
  v.assign(n, x);
}

inline void require(bool ok, const char* name, const std::string& what) {
  if (!ok)
    throw parameter_error(name, what);
}
/// The same for a literal message: no string is built unless the check fails (these checks run
/// in the step, which allocates nothing).
inline void require(bool ok, const char* name, const char* what) {
  if (!ok) [[unlikely]]
    throw parameter_error(name, what);
}
} // namespace detail

} // namespace gdem
