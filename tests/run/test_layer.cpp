// The run layer: observers, thermo.csv rows, summary.json and dump frames (gdem/run/, io/).
#include "support/support.hpp"

#include <gdem/ensemble/constant_volume.hpp>
#include <gdem/io/lammps_dump.hpp>
#include <gdem/run/observer.hpp>
#include <gdem/run/summary.hpp>
#include <gdem/run/thermo.hpp>

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

/// A sheared dense packing of 60 spheres (constant_volume, frictional Hooke law).
auto sheared_packing() {
  auto [p, cell] = gdem_test::dense_packing({.n = 60, .phi = 0.6, .seed = 3});
  return gdem::simulation(std::move(p), cell, gdem_test::elastic_law<gdem::hooke<double>>(),
                          gdem::constant_volume<double>(1e-3), gdem::all_pairs<double>{}, 0.01);
}

std::filesystem::path scratch(const char* name) {
  const auto dir = std::filesystem::temp_directory_path() / "gdem_test_run_layer";
  std::filesystem::create_directories(dir);
  return dir / name;
}

std::vector<std::string> lines_of(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);)
    out.push_back(l);
  return out;
}

} // namespace

TEST_CASE("observers run at the multiples of their period, in order, with the state then") {
  auto sim = sheared_packing();
  std::vector<std::pair<char, std::uint64_t>> calls;
  auto a = [&](const auto& s) { calls.emplace_back('a', s.step_count()); };
  auto b = [&](const auto& s) { calls.emplace_back('b', s.step_count()); };
  gdem::run::advance(sim, 12, gdem::run::every(3, a), gdem::run::every(4, b));
  CHECK(sim.step_count() == 12);
  const std::vector<std::pair<char, std::uint64_t>> expected{
      {'a', 3}, {'b', 4}, {'a', 6}, {'b', 8}, {'a', 9}, {'a', 12}, {'b', 12}};
  CHECK(calls == expected);
  CHECK_THROWS_AS((void)gdem::run::every(0, a), gdem::parameter_error);
}

TEST_CASE("a thermo.csv row parses back to the sample that wrote it") {
  auto sim = sheared_packing();
  sim.run(20);
  auto s = gdem::run::observe_thermo(sim, 1.0, gdem_test::density);
  gdem::run::observe_microstructure(sim, s);
  s.step = 20;
  s.phase = 1;
  const std::string row = gdem::run::thermo_row(s);
  REQUIRE(row.back() == '\n');
  const std::string header = gdem::run::thermo_header();
  CHECK(std::count(row.begin(), row.end(), ',') == std::count(header.begin(), header.end(), ','));
  gdem::run::thermo_sample back;
  REQUIRE(gdem::run::parse_thermo_row(row, back));
  CHECK(gdem::run::thermo_row(back) == row);
  CHECK(back.contacts == sim.force_bearing_count());
  CHECK(back.p == doctest::Approx(sim.stress().trace() / 3).epsilon(1e-9));
  CHECK_FALSE(gdem::run::parse_thermo_row("1,2,3\n", back));
}

TEST_CASE("thermo_writer: header and whole rows; production rows read back, preparation not") {
  auto sim = sheared_packing();
  const auto path = scratch("thermo.csv");
  gdem::run::thermo_writer w;
  w.create(path.string());
  for (int k = 0; k < 6; ++k) {
    sim.run(5);
    auto s = gdem::run::observe_thermo(sim, 1.0, gdem_test::density);
    s.step = sim.step_count();
    s.phase = k < 2 ? 0 : 1;
    w.write(s);
  }
  w.close();
  const auto lines = lines_of(path);
  REQUIRE(lines.size() == 7);
  CHECK(lines[0] + "\n" == gdem::run::thermo_header());
  const auto rows = gdem::run::read_production_rows(path.string());
  REQUIRE(rows.size() == 4);
  CHECK(rows.front().step == 15);
  CHECK(rows.back().step == 30);
  // Beyond max_samples every other row is dropped.
  const auto thinned = gdem::run::read_production_rows(path.string(), 3);
  REQUIRE(thinned.size() == 2);
  CHECK(thinned[0].step == 15);
  CHECK(thinned[1].step == 25);
}

TEST_CASE("summarise: the steady window of a stationary constant_volume series, every key") {
  std::vector<gdem::run::thermo_sample> all(4096);
  std::mt19937_64 g(5), gf(7);
  std::normal_distribution<double> noise;
  const double pi = std::numbers::pi;
  for (std::size_t i = 0; i < all.size(); ++i) {
    auto& s = all[i];
    s.step = 10 * i;
    s.time = 0.1 * double(i);
    s.phase = 1;
    s.phi = 0.6;
    s.p = 1e-3 * (1 + 0.05 * noise(g));
    s.sigma = s.p * gdem::mat3<double>::Identity(); // compression positive
    s.sigma(0, 1) = s.sigma(1, 0) = -3e-4 * (1 + 0.05 * noise(g));
    s.f(0, 1) = 2e-3 * s.time; // L_xy = 2 gamma_dot
    s.z = s.z2 = 5;
    // Fabric major axis at 105 deg from x, 30 deg from D's compressive axis (135 deg), noisy.
    const double a = 0.05 * (1 + 0.05 * noise(gf)), alpha = 105 * pi / 180 + 0.05 * noise(gf);
    s.fabric = gdem::mat3<double>::Identity() / 3;
    s.fabric(0, 0) += a * std::cos(2 * alpha);
    s.fabric(1, 1) -= a * std::cos(2 * alpha);
    s.fabric(0, 1) = s.fabric(1, 0) = a * std::sin(2 * alpha);
  }
  gdem::run::summary_options o;
  o.watch = gdem::fixed_volume_signals;
  auto j = gdem::run::summarise(all, gdem::io::json::make_object(), o);
  const std::string text = j.dump();
  for (const char* key :
       {"\"parameters\"", "\"steady_state_found\": true", "\"steady_start_step\": 0",
        "\"steady_state_watched\": [", "\"samples\": 4096", "\"flowing\": true", "\"mu1\"",
        "\"stress_shear_ratio\"", "\"theta_c\"", "\"window\"", "\"plateau_found\""})
    CHECK_MESSAGE(text.find(key) != std::string::npos, key);
  CHECK(text.find("\"sigma_xy\"]") != std::string::npos);

  // theta_c's error: the spread of the 16 sub-blocks' angles (each block's mean fabric against
  // the constant D, major axis 0.5 atan2(2 A_xy, A_xx - A_yy)) over sqrt(16).
  const double mean = std::stod(j["steady"]["theta_c"]["mean"].dump());
  const double err = std::stod(j["steady"]["theta_c"]["stderr"].dump());
  std::vector<double> theta;
  for (std::size_t b = 0; b < 16; ++b) {
    gdem::mat3<double> fb = gdem::mat3<double>::Zero();
    for (std::size_t i = b * 256; i < (b + 1) * 256; ++i)
      fb += all[i].fabric / 256;
    const double major = 0.5 * std::atan2(2 * fb(0, 1), fb(0, 0) - fb(1, 1));
    theta.push_back(std::abs(std::remainder(major - 135 * pi / 180, pi)) * 180 / pi);
  }
  double m = 0, s2 = 0;
  for (double x : theta)
    m += x / 16;
  for (double x : theta)
    s2 += (x - m) * (x - m);
  const double expected = std::sqrt(s2 / 15 / 16);
  MESSAGE("theta_c " << mean << " +- " << err << " deg (sub-blocks: " << expected << ")");
  CHECK(mean == doctest::Approx(30).epsilon(0.01));
  REQUIRE(std::isfinite(err));
  CHECK(err > 0);
  CHECK(err == doctest::Approx(expected).epsilon(1e-6));
  // About the per-sample angle noise, 0.05 rad, over sqrt(4096) samples.
  CHECK(err > 0.5 * 0.05 * 180 / pi / 64);
  CHECK(err < 2 * 0.05 * 180 / pi / 64);
  // Not flowing (no strain): theta_c and its error are null.
  auto still = all;
  for (auto& s : still)
    s.f = gdem::mat3<double>::Identity();
  auto js = gdem::run::summarise(still, gdem::io::json::make_object(), o);
  CHECK(js["flowing"].dump() == "false\n");
  CHECK(js["steady"]["theta_c"]["mean"].dump() == "null\n");
  CHECK(js["steady"]["theta_c"]["stderr"].dump() == "null\n");

  o.watch = gdem::stress_controlled_signals;
  CHECK(gdem::run::summarise(all, gdem::io::json::make_object(), o)
            .dump()
            .find("\"steady_state_found\": false") != std::string::npos);
}

namespace {

/// A stress-controlled thermo.csv of 4096 production rows: phi and the shear rate noisy about
/// 0.6 and 1e-3, each changed by `trend` (relative) over the run.
std::filesystem::path stress_controlled_thermo(const char* name, double trend) {
  const auto path = scratch(name);
  gdem::run::thermo_writer out;
  out.create(path.string());
  std::mt19937_64 g(11);
  std::normal_distribution<double> noise;
  gdem::run::thermo_sample s;
  s.phase = 1;
  s.p = 1e-3;
  s.sigma = s.p * gdem::mat3<double>::Identity();
  s.sigma(0, 1) = s.sigma(1, 0) = -3e-4;
  s.z = s.z2 = 5;
  const std::size_t n = 4096;
  for (std::size_t i = 0; i < n; ++i) {
    const double u = double(i) / double(n - 1);
    s.step = 10 * i;
    s.time = 0.1 * double(i);
    s.phi = 0.6 * (1 - trend * u) + 1e-3 * noise(g);
    s.f(0, 1) += 0.1 * 1e-3 * (1 + trend * u + 0.1 * noise(g));
    out.write(s);
  }
  out.close();
  return path;
}

double number(const gdem::io::json& j) {
  return std::stod(j.dump());
}
bool flag(const gdem::io::json& j) {
  return j.dump().rfind("true", 0) == 0;
}

} // namespace

TEST_CASE("summary.json reports the drift test on the watched series of its window") {
  gdem::run::summary_options o; // stress-controlled: phi and the shear rate watched
  auto trend = gdem::run::summarise_thermo(stress_controlled_thermo("trend.csv", 0.1).string(),
                                           gdem::io::json::make_object(), o);
  auto flat = gdem::run::summarise_thermo(stress_controlled_thermo("flat.csv", 0.0).string(),
                                          gdem::io::json::make_object(), o);
  CHECK(trend.dump().find("\"steady_state_found\": false") != std::string::npos);
  CHECK(flat.dump().find("\"steady_state_found\": true") != std::string::npos);
  for (const std::string name : {"phi", "shear_rate"}) {
    CAPTURE(name);
    auto dt = trend["steady"]["drift"][name];
    auto df = flat["steady"]["drift"][name];
    // phi falls and the rate grows by 10% over the run, 2.5% between the halves of the window
    // (the second half of production, no steady start passing).
    const double sign = name == "phi" ? -1 : 1;
    CHECK(sign * number(dt["drift"]) > 2 * number(dt["drift_error"]));
    CHECK(sign * number(dt["drift"]) > 0.01 * number(dt["mean_first"]));
    CHECK(number(dt["mean_second"]) - number(dt["mean_first"]) ==
          doctest::Approx(number(dt["drift"])));
    CHECK_FALSE(flag(dt["steady"]));
    CHECK(std::abs(number(df["drift"])) <= 2 * number(df["drift_error"]));
    CHECK(number(df["drift_error"]) > 0);
    CHECK(flag(df["steady"]));
    CHECK(flag(df["plateau"]));
  }
  // Only the watched series are tested.
  const std::string text = flat["steady"]["drift"].dump();
  CHECK(text.find("\"p\"") == std::string::npos);
  CHECK(text.find("\"sigma_xy\"") == std::string::npos);
}

TEST_CASE("dump_writer: whole frames of every particle") {
  auto sim = sheared_packing();
  const auto path = scratch("dump.lammpstrj");
  gdem::io::dump_writer d;
  d.open(path.string());
  d.write(sim, 0);
  sim.run(3);
  d.write(sim, 3);
  d.close();
  const auto lines = lines_of(path);
  REQUIRE(lines.size() == 2 * (9 + 60));
  CHECK(lines[0] == "ITEM: TIMESTEP");
  CHECK(lines[3] == "60");
  CHECK(lines[69 + 1] == "3");
}

TEST_CASE("window_velocity_gradient: a wandering F_yz does not tilt the mean L") {
  // dF/dt = L F with L_xy = 5e-3 fixed and L_yz = +-e alternating in long stretches (mean 0):
  // F_yz wanders while F_xy reaches ~700, as in a long stress-controlled run.
  using m3 = gdem::mat3<double>;
  std::vector<gdem::run::thermo_sample> all(4001);
  const double rate = 5e-3, dt = 35.0, e = 2e-6;
  m3 f = m3::Identity();
  for (std::size_t i = 0; i < all.size(); ++i) {
    all[i].time = dt * double(i);
    all[i].f = f;
    m3 l = m3::Zero();
    l(0, 1) = rate;
    l(1, 2) = (i / 1000) % 2 == 0 ? e : -e;
    f = m3((l * dt).exp()) * f;
  }
  const m3 l = gdem::run::window_velocity_gradient(all.begin(), all.end());
  CHECK(l(0, 1) == doctest::Approx(rate).epsilon(1e-9));
  CHECK(std::abs(l(0, 2)) < 1e-12);
  CHECK(std::abs(l(1, 2)) < 1e-12);
  // The end-to-end log, which the mean replaces, tilts L_xz by ~ L_xy * (mean drift of F_yz).
  const m3 ends = m3(m3(all.back().f * all.front().f.inverse()).log()) / all.back().time;
  CHECK(std::abs(ends(0, 2)) > 1e-2 * rate);
  // The summary's form, a block's share of the window's interval logs, is the same sum bit for bit.
  using gdem::run::mean_velocity_gradient;
  const auto logs = gdem::run::interval_logs(all.begin(), all.end());
  CHECK((mean_velocity_gradient(all.begin(), all.end(), logs.begin()) == l));
  const m3 block = gdem::run::window_velocity_gradient(all.begin() + 1000, all.begin() + 2500);
  CHECK((mean_velocity_gradient(all.begin() + 1000, all.begin() + 2500, logs.begin() + 1000) ==
         block));
  CHECK((mean_velocity_gradient(all.begin() + 7, all.begin() + 8, logs.begin() + 7) == m3::Zero()));
}

TEST_CASE("current_frame_shear: the slope is L_xy at large strain, where F_xy's is not") {
  // F = s (I + gamma e_x e_y^T): an isotropic breathing s of 1e-3 at gamma ~ 400, as in a long
  // stress-controlled run; L_xy = d gamma / dt exactly.
  std::vector<gdem::run::thermo_sample> all(2000);
  std::mt19937_64 g(3);
  std::normal_distribution<double> noise;
  const double rate = 1e-3;
  for (std::size_t i = 0; i < all.size(); ++i) {
    auto& s = all[i];
    s.time = 0.5 * double(i);
    const double breath = 1.05 * (1 + 1e-3 * noise(g));
    s.f = breath * gdem::mat3<double>::Identity();
    s.f(0, 1) = breath * (400 + rate * s.time);
  }
  const auto shear = gdem::run::current_frame_shear(all);
  REQUIRE(shear.size() == all.size());
  CHECK(shear.front() == 0.0);
  double worst = 0, worst_raw = 0;
  for (std::size_t i = 1; i < all.size(); ++i) {
    const double dt = all[i].time - all[i - 1].time;
    worst = std::max(worst, std::abs((shear[i] - shear[i - 1]) / dt - rate));
    worst_raw = std::max(worst_raw, std::abs((all[i].f(0, 1) - all[i - 1].f(0, 1)) / dt - rate));
  }
  CHECK(worst < 1e-5);    // (s_{i+1}/s_i) rate
  CHECK(worst_raw > 0.1); // 400 (s_{i+1} - s_i)/dt

  // With a stationary phi the run is certified steady from its start.
  for (std::size_t i = 0; i < all.size(); ++i) {
    auto& s = all[i];
    s.step = 10 * i;
    s.phase = 1;
    s.phi = 0.55 + 1e-3 * noise(g);
    s.p = 1e-4;
    s.sigma = s.p * gdem::mat3<double>::Identity();
    s.sigma(0, 1) = s.sigma(1, 0) = -5e-5;
    s.z = s.z2 = 4;
  }
  gdem::run::summary_options o;
  o.watch = gdem::stress_controlled_signals;
  const std::string text = gdem::run::summarise(all, gdem::io::json::make_object(), o).dump();
  CHECK(text.find("\"steady_state_found\": true") != std::string::npos);
}
