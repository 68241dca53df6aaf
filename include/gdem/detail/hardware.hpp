// gdem/detail/hardware.hpp — compiler and CPU helpers of the hot loops: forced inlining,
// prefetch hints, a value the optimiser cannot branch on, PREFETCHW detection, and a libm-free
// round-to-nearest. None of them changes a result.
#pragma once

#include <cfloat>
#include <cmath>
#include <concepts>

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

namespace gdem::detail {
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
} // namespace gdem::detail
