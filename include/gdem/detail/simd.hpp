// gdem/detail/simd.hpp — packs of scalars for the force kernel's loops over pairs: GCC and Clang
// vector extensions as wide as the build's flags allow (SSE2 16 B, AVX 32 B, AVX-512 64 B).
// Arithmetic on a pack is the same IEEE arithmetic lane by lane as on scalars, so code written
// once for both gives bitwise the same values.
#pragma once

#include <cfloat>
#include <cstddef>

#if (defined(__GNUC__) || defined(__clang__)) && !defined(__FAST_MATH__) &&                        \
    defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD == 0
#define GDEM_SIMD 1
#if defined(__AVX512F__)
#define GDEM_SIMD_BYTES 64
#elif defined(__AVX__)
#define GDEM_SIMD_BYTES 32
#else
#define GDEM_SIMD_BYTES 16
#endif
#else
#define GDEM_SIMD 0
#endif

namespace gdem::detail::simd {

#if GDEM_SIMD
template <class T>
struct pack_of {};
template <>
struct pack_of<double> {
  typedef double type __attribute__((vector_size(GDEM_SIMD_BYTES)));
};
template <>
struct pack_of<float> {
  typedef float type __attribute__((vector_size(GDEM_SIMD_BYTES)));
};
/// A pack of lanes<T> values of T (no pack for other types: the kernels keep their scalar loop).
template <class T>
using pack = typename pack_of<T>::type;
template <class T>
inline constexpr std::size_t lanes = requires {
  typename pack_of<T>::type;
}
? GDEM_SIMD_BYTES / sizeof(T) : 0;

/// round_small (hardware.hpp) on every lane: the same two additions.
template <class P>
[[gnu::always_inline]] inline P round_small(P x) noexcept {
  using T = decltype(x[0] + 0);
  if constexpr (sizeof(T) == 8) {
    const T c = 6755399441055744.0; // 1.5 2^52
    return (x + c) - c;
  } else {
    const T c = 12582912.0f; // 1.5 2^23
    return (x + c) - c;
  }
}
#else
template <class T>
inline constexpr std::size_t lanes = 0;
#endif

} // namespace gdem::detail::simd
