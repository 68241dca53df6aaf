// gdem/core/types.hpp — scalar, vector and matrix types used throughout gdem.
//
// The scalar type is a template parameter everywhere (double by default; float compiles).
// Vectors and tensors are Eigen fixed-size objects: a 3-vector is `vec3<T>`, a 3x3 tensor
// `mat3<T>`. Tensor index convention (THEORY.md section 4): L_ij = dv_i / dx_j, so the velocity
// field is v = L x.
#pragma once

#include <Eigen/Core>
#include <Eigen/Dense>
#include <cfloat>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <stdexcept>
#include <string>

/// Force inlining of the per-contact kernels into the fused force loop.
#if defined(__GNUC__) || defined(__clang__)
#define GDEM_ALWAYS_INLINE [[gnu::always_inline]] inline
#else
#define GDEM_ALWAYS_INLINE inline
#endif
/// The same for a lambda, placed after its parameter list.
#if defined(__GNUC__) || defined(__clang__)
#define GDEM_LAMBDA_INLINE __attribute__((always_inline))
#else
#define GDEM_LAMBDA_INLINE
#endif

/// Hint that *addr will be read (rw = 0) or written (rw = 1) soon; no effect on results. (On
/// generic x86-64, GCC emits a read prefetch for rw = 1 too; detail::prefetchw below fetches
/// the line for writing.)
#if defined(__GNUC__) || defined(__clang__)
#define GDEM_PREFETCH(addr, rw) __builtin_prefetch((addr), (rw), 3)
#else
#define GDEM_PREFETCH(addr, rw) ((void)(addr))
#endif

#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__) && !defined(_MSC_VER)
#define GDEM_X86_ASM 1
#endif

namespace gdem::detail {
/// Hide x's value from the optimiser (no instruction emitted): what the compiler cannot see it
/// cannot branch on. A 0/1 flag computed by a comparison then stays a register value (SETcc)
/// rather than becoming a branch on the comparison itself, which is unpredictable for contacts.
template <class X>
GDEM_ALWAYS_INLINE void opaque(X& x) noexcept {
#if defined(__GNUC__) || defined(__clang__)
  asm("" : "+r"(x));
#else
  (void)x;
#endif
}

/// Whether this CPU has PREFETCHW (fetch a cache line for writing: exclusive, so that a later store
/// need not wait for other cores to drop their copies); read once.
inline bool has_prefetchw() noexcept {
#if defined(GDEM_X86_ASM)
  static const bool yes = [] {
    const auto cpuid = [](unsigned leaf, unsigned& a, unsigned& c) {
      unsigned b = 0, d = 0;
      asm volatile("cpuid" : "=a"(a), "=b"(b), "=c"(c), "=d"(d) : "a"(leaf), "c"(0u));
    };
    unsigned a = 0, c = 0;
    cpuid(0x80000000u, a, c); // highest extended leaf
    if (a < 0x80000001u)
      return false;
    cpuid(0x80000001u, a, c);
    return (c & (1u << 8)) != 0; // ECX bit 8: PRFCHW (AMD: 3DNowPrefetch)
  }();
  return yes;
#else
  return false;
#endif
}
/// PREFETCHW of the line holding *p; only call when has_prefetchw(). No effect on results.
inline void prefetchw(const void* p) noexcept {
#if defined(GDEM_X86_ASM)
  asm volatile("prefetchw %0" ::"m"(*static_cast<const char*>(p)));
#else
  (void)p;
#endif
}
} // namespace gdem::detail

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
/// Nearest integer of a small x (|x| < 2^51 for double, 2^22 for float), ties to even, in two
/// additions: x + 1.5 2^52 rounds to an integer in round-to-nearest mode. No libm call and no
/// SSE4.1 needed, and it vectorises. Under -ffast-math (which may fold the additions) or excess
/// precision it falls back to std::nearbyint.
template <class T>
GDEM_ALWAYS_INLINE T round_small(T x) noexcept {
#if !defined(__FAST_MATH__) && defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD == 0
  if constexpr (std::same_as<T, double>) {
    constexpr double c = 6755399441055744.0; // 1.5 * 2^52
    return (x + c) - c;
  } else if constexpr (std::same_as<T, float>) {
    constexpr float c = 12582912.0f; // 1.5 * 2^23
    return (x + c) - c;
  } else
#endif
    return std::nearbyint(x);
}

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
