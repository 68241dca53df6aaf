// roofline — the attainable rates of one core: STREAM-like copy and triad bandwidth (arrays in L1,
// in L2 and far beyond the last-level cache) and the peak of independent multiply-add chains,
// scalar and at the widest vector width the build's flags allow. docs/performance.md compares
// each pass of the step with these rates.
//
//   roofline [--mib M] [--reps R]
//
// Bytes are counted as STREAM does: copy a[i] = b[i] moves 16 B per element, triad
// a[i] = b[i] + s c[i] 24 B (the write-allocate read of a is not counted). A multiply-add is two
// flops per lane, whether the build fuses it (FMA) or not. Each figure is the best of R runs.
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace {

using clock_type = std::chrono::steady_clock;

double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

/// Keep v in a register the optimiser cannot see through (no instruction emitted).
template <class V>
inline void keep(V& v) {
  asm volatile("" : "+x"(v));
}

/// Best time of `reps` runs of f().
template <class F>
double best_of(int reps, F&& f) {
  double best = 1e300;
  for (int r = 0; r < reps; ++r) {
    const auto t0 = clock_type::now();
    f();
    best = std::min(best, seconds_since(t0));
  }
  return best;
}

struct bandwidth {
  double copy_gbs, triad_gbs;
};

/// Copy and triad over arrays of n doubles, each kernel repeated until it has moved ~`volume`
/// bytes per timed run.
bandwidth stream(std::size_t n, int reps, double volume) {
  std::vector<double> a(n, 0.0), b(n, 1.0), c(n, 2.0);
  double* pa = a.data();
  const double* pb = b.data();
  const double* pc = c.data();
  const double s = 3.0;
  const int inner = std::max(1, static_cast<int>(volume / (24.0 * double(n))));
  const double t_copy = best_of(reps, [&] {
    for (int it = 0; it < inner; ++it) {
      for (std::size_t i = 0; i < n; ++i)
        pa[i] = pb[i];
      asm volatile("" ::"r"(pa) : "memory");
    }
  });
  const double t_triad = best_of(reps, [&] {
    for (int it = 0; it < inner; ++it) {
      for (std::size_t i = 0; i < n; ++i)
        pa[i] = pb[i] + s * pc[i];
      asm volatile("" ::"r"(pa) : "memory");
    }
  });
  if (a[n / 2] != 7.0) // the triad's value: catches a loop the compiler dropped
    std::fprintf(stderr, "roofline: triad result %g, expected 7\n", a[n / 2]);
  return {16.0 * double(n) * inner / t_copy / 1e9, 24.0 * double(n) * inner / t_triad / 1e9};
}

#if defined(__AVX512F__)
constexpr int vector_bytes = 64;
constexpr const char* vector_name = "AVX-512";
#elif defined(__AVX__)
constexpr int vector_bytes = 32;
constexpr const char* vector_name = "AVX";
#else
constexpr int vector_bytes = 16;
constexpr const char* vector_name = "SSE2";
#endif
#if defined(__FMA__)
constexpr const char* madd_name = "FMA";
#else
constexpr const char* madd_name = "mul+add";
#endif

/// The first lane of a double or of a vector of doubles.
template <class V>
double first_lane(const V& v) {
  if constexpr (std::is_same_v<V, double>)
    return v;
  else
    return v[0];
}

/// Independent chains x_c <- x_c a + b of type V (a double or a vector of doubles), one per C,
/// each `steps` long, held in registers; returns the sum of the chains' first lanes.
template <class V, std::size_t... C>
double madd_chains(long steps, std::index_sequence<C...>) {
  V x[] = {(V{} + (1.0 + 1e-3 * double(C)))...};
  V a = V{} + 0.999999, b = V{} + 1e-6;
  keep(a);
  keep(b);
  for (long s = 0; s < steps; ++s)
    ((x[C] = x[C] * a + b, keep(x[C])), ...);
  return (first_lane(x[C]) + ...);
}

/// GFLOP/s of madd_chains (best of `reps`).
template <class V, int Chains>
double madd_peak(long steps, int reps, int lanes) {
  double sink = 0;
  const double t =
      best_of(reps, [&] { sink += madd_chains<V>(steps, std::make_index_sequence<Chains>{}); });
  if (!(sink > 0))
    std::fprintf(stderr, "roofline: chains lost\n");
  return 2.0 * lanes * Chains * double(steps) / t / 1e9;
}

} // namespace

int main(int argc, char** argv) {
  std::size_t mib = 128; // per array, far beyond the last-level cache
  int reps = 5;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--mib" && a + 1 < argc)
      mib = std::strtoul(argv[++a], nullptr, 10);
    else if (arg == "--reps" && a + 1 < argc)
      reps = std::atoi(argv[++a]);
    else {
      std::fprintf(stderr, "usage: roofline [--mib M] [--reps R]\n");
      return 2;
    }
  }
  if (mib == 0 || reps <= 0) {
    std::fprintf(stderr, "roofline: --mib and --reps must be > 0\n");
    return 2;
  }
  std::printf("# one core; bandwidth as STREAM counts it (copy 16 B, triad 24 B per element)\n");
  std::printf("%-28s %12s %12s\n", "arrays (3 of)", "copy GB/s", "triad GB/s");
  const struct {
    const char* name;
    std::size_t bytes;
  } sizes[] = {{"8 KiB (L1)", std::size_t(8) << 10},
               {"256 KiB (L2)", std::size_t(256) << 10},
               {"memory", mib << 20}};
  for (const auto& sz : sizes) {
    const bandwidth bw = stream(sz.bytes / sizeof(double), reps, 2e9);
    std::string label = sz.name;
    if (sz.bytes == (mib << 20))
      label = std::to_string(mib) + " MiB (memory)";
    std::printf("%-28s %12.1f %12.1f\n", label.c_str(), bw.copy_gbs, bw.triad_gbs);
  }
  using vd = double __attribute__((vector_size(vector_bytes)));
  constexpr int lanes = vector_bytes / 8;
  const long steps = 50'000'000;
  const double scalar = madd_peak<double, 12>(steps, reps, 1);
  const double vector = madd_peak<vd, 12>(steps / lanes, reps, lanes);
  std::printf("# multiply-add (%s), 12 independent chains, 2 flops per lane\n", madd_name);
  std::printf("%-28s %12.2f GFLOP/s\n", "scalar double", scalar);
  std::printf("%-28s %12.2f GFLOP/s\n",
              (std::string(vector_name) + " double x" + std::to_string(lanes)).c_str(), vector);
  return 0;
}
