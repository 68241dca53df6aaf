// Triclinic cell (docs/theory.md §3): minimum image, widths, wrapping, flips, F.
#include <gdem/core/cell.hpp>

#include <doctest/doctest.h>

#include <random>

using gdem::int_mat3;
using gdem::mat3;
using gdem::triclinic_cell;
using gdem::vec3;

namespace {
mat3<double> random_tilted_h(std::mt19937_64& g, double max_tilt) {
  std::uniform_real_distribution<double> len(4.0, 8.0), tilt(-max_tilt, max_tilt);
  mat3<double> h = mat3<double>::Zero();
  h(0, 0) = len(g);
  h(1, 1) = len(g);
  h(2, 2) = len(g);
  h(0, 1) = tilt(g) * h(0, 0);
  h(0, 2) = tilt(g) * h(0, 0);
  h(1, 2) = tilt(g) * h(1, 1);
  return h;
}
} // namespace

TEST_CASE("minimum image equals an explicit search over the 27 neighbouring images") {
  std::mt19937_64 g(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    // Strongly tilted but reduced cells (|tilt| <= 0.5 length): the limit the flips maintain.
    const triclinic_cell<double> c(random_tilted_h(g, 0.5));
    const double rmax = 0.5 * c.min_width();
    for (int k = 0; k < 50; ++k) {
      const vec3<double> si(u(g), u(g), u(g)), sj(u(g), u(g), u(g));
      const vec3<double> r = c.min_image(si, sj);
      double best = 1e300;
      vec3<double> best_r = vec3<double>::Zero();
      for (int a = -1; a <= 1; ++a)
        for (int b = -1; b <= 1; ++b)
          for (int cc = -1; cc <= 1; ++cc) {
            const vec3<double> rr = c.h() * (si - sj + vec3<double>(a, b, cc));
            if (rr.norm() < best) {
              best = rr.norm();
              best_r = rr;
            }
          }
      // Unique answer whenever the separation is within half the smallest width.
      if (best < rmax)
        CHECK((r - best_r).norm() < 1e-12);
      CHECK(r.norm() >= best - 1e-12);
    }
  }
}

TEST_CASE("perpendicular widths are the distances between opposite faces") {
  std::mt19937_64 g(5);
  for (int trial = 0; trial < 50; ++trial) {
    const triclinic_cell<double> c(random_tilted_h(g, 0.9));
    const mat3<double>& h = c.h();
    for (int k = 0; k < 3; ++k) {
      const vec3<double> a = h.col((k + 1) % 3), b = h.col((k + 2) % 3);
      const vec3<double> n = a.cross(b).normalized();
      CHECK(c.width(k) == doctest::Approx(std::abs(n.dot(h.col(k)))).epsilon(1e-12));
    }
    CHECK(c.volume() == doctest::Approx(h.determinant()).epsilon(1e-12));
    CHECK((c.h_inv() * h - mat3<double>::Identity()).norm() < 1e-12);
  }
}

TEST_CASE("flips reduce the tilts, keep every position and leave F continuous") {
  std::mt19937_64 g(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    triclinic_cell<double> c(10, 9, 8);
    const mat3<double> h_init = c.h();
    mat3<double> h = random_tilted_h(g, 2.5); // far beyond the reduction limit
    h.diagonal() = h_init.diagonal();
    c.set_h(h);
    const mat3<double> f_before = c.deformation_gradient();
    std::vector<vec3<double>> s(20), r(20);
    for (std::size_t i = 0; i < s.size(); ++i) {
      s[i] = vec3<double>(u(g), u(g), u(g));
      r[i] = c.to_real(s[i]);
    }
    const double width_before = c.min_width();
    const int_mat3 m = c.reduce();
    CHECK(std::abs(m.cast<double>().determinant()) == doctest::Approx(1.0));
    CHECK(std::abs(c.h()(0, 1)) <= 0.5 * c.h()(0, 0) + 1e-12);
    CHECK(std::abs(c.h()(0, 2)) <= 0.5 * c.h()(0, 0) + 1e-12);
    CHECK(std::abs(c.h()(1, 2)) <= 0.5 * c.h()(1, 1) + 1e-12);
    CHECK(c.min_width() >= width_before - 1e-12);
    CHECK(c.volume() == doctest::Approx(h.determinant()).epsilon(1e-12));
    CHECK((c.deformation_gradient() - f_before).norm() < 1e-12);
    const int_mat3 m_inv = gdem::unimodular_inverse(m);
    for (std::size_t i = 0; i < s.size(); ++i) {
      const vec3<double> s_new = triclinic_cell<double>::apply_flip_to_reduced(m_inv, s[i]);
      CHECK((s_new.array() >= 0.0).all());
      CHECK((s_new.array() < 1.0).all());
      // Same point modulo the lattice: r_new - r is a lattice vector.
      const vec3<double> k = c.h_inv() * (c.to_real(s_new) - r[i]);
      CHECK((k - k.array().round().matrix()).norm() < 1e-9);
      // Minimum-image separations are unchanged.
      if (i > 0) {
        const vec3<double> s_prev = triclinic_cell<double>::apply_flip_to_reduced(m_inv, s[i - 1]);
        triclinic_cell<double> old_c(h);
        const vec3<double> d_old = old_c.min_image(s[i], s[i - 1]);
        if (d_old.norm() < 0.5 * old_c.min_width())
          CHECK((c.min_image(s_new, s_prev) - d_old).norm() < 1e-9);
      }
    }
  }
}

TEST_CASE("bad cells and cutoffs are rejected with the parameter's name") {
  mat3<double> h = mat3<double>::Identity();
  h(1, 0) = 0.1;
  CHECK_THROWS_WITH_AS(triclinic_cell<double>{h}, doctest::Contains("cell.H"),
                       gdem::parameter_error);
  triclinic_cell<double> c(4, 4, 4);
  CHECK_NOTHROW(c.check_cutoff(1.9));
  CHECK_THROWS_WITH_AS(c.check_cutoff(2.1), doctest::Contains("neighbour.cutoff"),
                       gdem::parameter_error);
}

TEST_CASE("float instantiation compiles and wraps") {
  const triclinic_cell<float> c(3.f, 3.f, 3.f);
  const vec3<float> s = triclinic_cell<float>::wrap(vec3<float>(-0.25f, 1.25f, 0.5f));
  CHECK(s[0] == doctest::Approx(0.75f));
  CHECK(s[1] == doctest::Approx(0.25f));
  CHECK(c.volume() == doctest::Approx(27.f));
}
