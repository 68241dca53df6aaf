// No allocation in the step: once a simulation has run long enough for its buffers to reach their
// working sizes, steps allocate nothing, including the steps that refilter or rebuild the pair
// list and sort the particles. This binary (an area of its own, since it replaces the global
// allocation functions) counts allocations only while a window is open:
//  - with glibc and no AddressSanitizer, at the level of malloc (malloc, calloc, realloc and the
//    aligned forms, forwarded to glibc's __libc_* entry points), which also sees what
//    Eigen::aligned_allocator (the particle arrays) and the OpenMP runtime allocate;
//  - otherwise (sanitizer builds, other C libraries), at the level of the global operator new.
#include "support/support.hpp"

#include <gdem/contact/hertz_mindlin.hpp>
#include <gdem/contact/hooke.hpp>
#include <gdem/ensemble/constant_stress.hpp>
#include <gdem/ensemble/constant_volume.hpp>
#include <gdem/neighbour/linked_cells.hpp>
#include <gdem/neighbour/nested_verlet_list.hpp>
#include <gdem/neighbour/verlet_list.hpp>

#include <doctest/doctest.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <new>

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define GDEM_TEST_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define GDEM_TEST_ASAN 1
#endif
#if defined(__GLIBC__) && !defined(GDEM_TEST_ASAN)
#define GDEM_TEST_COUNT_MALLOC 1
#endif

namespace {

std::atomic<bool> counting{false};
std::atomic<long> allocations{0};

void note_allocation() noexcept {
  if (counting.load(std::memory_order_relaxed))
    allocations.fetch_add(1, std::memory_order_relaxed);
}

} // namespace

#if defined(GDEM_TEST_COUNT_MALLOC)
// glibc's own entry points, which its malloc family forwards to.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

void* malloc(std::size_t n) noexcept {
  note_allocation();
  return __libc_malloc(n);
}
void* calloc(std::size_t k, std::size_t n) noexcept {
  note_allocation();
  return __libc_calloc(k, n);
}
void* realloc(void* p, std::size_t n) noexcept {
  note_allocation();
  return __libc_realloc(p, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) noexcept {
  note_allocation();
  return __libc_memalign(a, n);
}
void* memalign(std::size_t a, std::size_t n) noexcept {
  note_allocation();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, std::size_t a, std::size_t n) noexcept {
  note_allocation();
  if (a < sizeof(void*) || (a & (a - 1)) != 0)
    return EINVAL;
  void* p = __libc_memalign(a, n);
  if (p == nullptr)
    return ENOMEM;
  *out = p;
  return 0;
}
}
#else
namespace {

void* counted_alloc(std::size_t n) {
  note_allocation();
  if (void* p = std::malloc(n == 0 ? 1 : n))
    return p;
  throw std::bad_alloc();
}

void* counted_alloc(std::size_t n, std::align_val_t al) {
  note_allocation();
  const auto a = static_cast<std::size_t>(al);
  if (n > std::size_t(-1) - 2 * a)
    throw std::bad_alloc();
  // std::aligned_alloc wants a size that is a multiple of the alignment (and not zero).
  if (void* p = std::aligned_alloc(a, n == 0 ? a : (n + a - 1) / a * a))
    return p;
  throw std::bad_alloc();
}

} // namespace

// Replacements of the global allocation functions (for this binary only).
void* operator new(std::size_t n) {
  return counted_alloc(n);
}
void* operator new[](std::size_t n) {
  return counted_alloc(n);
}
void* operator new(std::size_t n, std::align_val_t a) {
  return counted_alloc(n, a);
}
void* operator new[](std::size_t n, std::align_val_t a) {
  return counted_alloc(n, a);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
#endif

namespace {

struct window {
  long allocations = 0;
  std::size_t builds = 0, refilterings = 0;
};

/// Steps `warm` steps, then counts the allocations of the next `steps` (and the list builds in
/// them: the window must include some for the test to say anything about them).
template <class Sim>
window count_window(Sim& sim, int warm, int steps) {
  for (int k = 0; k < warm; ++k)
    sim.step();
  const std::size_t b0 = sim.neighbour().rebuild_count();
  std::size_t r0 = 0;
  if constexpr (requires { sim.neighbour().inner_rebuild_count(); })
    r0 = sim.neighbour().inner_rebuild_count();
  allocations = 0;
  counting = true;
  for (int k = 0; k < steps; ++k)
    sim.step();
  counting = false;
  window w{allocations.load(), sim.neighbour().rebuild_count() - b0, 0};
  if constexpr (requires { sim.neighbour().inner_rebuild_count(); })
    w.refilterings = sim.neighbour().inner_rebuild_count() - r0;
  return w;
}

gdem::step_options<double> options(double dt, unsigned threads) {
  gdem::step_options<double> o;
  o.dt = dt;
  o.threads = threads;
  o.sort_every = 1; // a spatial sort at every build: the sort is in the window too
  return o;
}

} // namespace

TEST_CASE("the counting allocator sees allocations (the window is open only while counting)") {
  allocations = 0;
  counting = true;
  auto* v = new std::vector<double>(1000, 1.0); // two allocations: the vector and its buffer
  counting = false;
  delete v;
  CHECK(allocations.load() == 2);
#if defined(GDEM_TEST_COUNT_MALLOC)
  // The particle arrays' allocator (Eigen::aligned_allocator) calls malloc itself.
  allocations = 0;
  counting = true;
  gdem::particles<double>::vec_array a(1000);
  counting = false;
  CHECK(allocations.load() == 1);
#endif
}

TEST_CASE("no allocation in the step: the paper's configuration, 1 and 2 threads") {
  // Hooke with friction, the stress-controlled cell under shear stress, the nested list, sorting
  // at every outer build.
  for (const unsigned threads : {1u, 2u}) {
    CAPTURE(threads);
    auto [p, c] =
        gdem_test::dense_packing({.n = 3000, .phi = 0.6, .seed = 5, .v = 0.02, .w = 0.02});
    const auto cal = gdem::calibrate_hooke<double>(0.3);
    gdem::stress_control<double> sc;
    sc.pressure = 1e-3;
    sc.shear_stress = 4e-4;
    gdem::simulation sim(p, c, gdem::hooke<double>(gdem::to_hooke_params(cal)),
                         gdem::constant_stress<double>(sc),
                         gdem::nested_verlet_list<double>(0.2, 0.02), options(cal.dt, threads));
    const window w = count_window(sim, 400, 150);
    CHECK(w.builds > 0);
    CHECK(w.refilterings > w.builds);
    CHECK(w.allocations == 0);
  }
}

TEST_CASE("no allocation in the step: constant volume with the plain lists") {
  const auto cal = gdem::calibrate_hooke<double>(0.3);
  auto [p, c] = gdem_test::dense_packing({.n = 1500, .phi = 0.6, .seed = 6, .v = 0.02, .w = 0.02});
  SUBCASE("verlet_list, Hooke, 2 threads") {
    gdem::simulation sim(p, c, gdem::hooke<double>(gdem::to_hooke_params(cal)),
                         gdem::constant_volume<double>(0.05), gdem::verlet_list<double>(0.1),
                         options(cal.dt, 2));
    const window w = count_window(sim, 150, 150);
    CHECK(w.builds > 0);
    CHECK(w.allocations == 0);
  }
  SUBCASE("linked_cells, Hertz-Mindlin") {
    gdem::hertz_mindlin<double>::params hm;
    hm.kn = cal.kn;
    hm.kt = cal.kt;
    hm.mu_s = 0.3;
    gdem::simulation sim(p, c, gdem::hertz_mindlin<double>(hm), gdem::constant_volume<double>(0.05),
                         gdem::linked_cells<double>{}, options(cal.dt, 1));
    const window w = count_window(sim, 100, 100);
    CHECK(w.builds > 0);
    CHECK(w.allocations == 0);
  }
}
