// Checkpoints and the approximate restart of format 3 (io/checkpoint.hpp,
// simulation::set_contact_histories; the exact one: test_restart.cpp): the file keeps
// every number exactly, a restart reproduces the re-evaluated original bitwise, the springs and
// the cell momentum matter, and bad files and histories are refused by line and key.
#include "support/support.hpp"

#include <gdem/gdem.hpp>
#include <gdem/io/checkpoint.hpp>

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

namespace {

using T = double;
using vec3 = gdem::vec3<double>;
using mat3 = gdem::mat3<double>;

/// A temporary file removed at the end of the scope.
struct temp_file {
  std::string path;
  explicit temp_file(const std::string& name)
      : path((std::filesystem::temp_directory_path() / ("gdem_test_" + name)).string()) {}
  ~temp_file() { std::remove(path.c_str()); }
  temp_file(const temp_file&) = delete;
  temp_file& operator=(const temp_file&) = delete;
};

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void put(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

/// ":<n>: " as the reader's messages name a line (built with a stream: GCC 12 warns falsely on
/// some chains of string concatenations).
std::string at_line(std::size_t n) {
  std::ostringstream os;
  os << ':' << n << ": ";
  return os.str();
}

/// Number of lines of a text that ends with a newline.
std::size_t lines_in(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

/// The same checkpoint in format 3: no continuation block, no end line.
std::string as_version3(std::string text) {
  const std::size_t c = text.find("\ncontinuation ");
  text.erase(c == std::string::npos ? text.rfind("end\n") : c + 1);
  return text.replace(0, std::string("gdem_checkpoint 4").size(), "gdem_checkpoint 3");
}

/// Write `body` to `path` and require the reader to refuse it with a message containing `what`.
void refused(const std::string& path, const std::string& body, const std::string& what) {
  put(path, body);
  CAPTURE(what);
  CHECK_THROWS_WITH_AS(gdem::io::read_checkpoint<double>(path), doctest::Contains(what.c_str()),
                       gdem::parameter_error);
}

/// The paper's configuration on a small dense packing: Hooke with friction, the stress-controlled
/// cell with an applied shear stress, the nested list; no spatial sorting (slots stay put).
struct paper_setup {
  gdem::hooke_calibration<T> cal = gdem::calibrate_hooke<T>(0.3);
  gdem::stress_control<T> sc;
  gdem::step_options<T> opt;
  std::pair<gdem::particles<T>, gdem::triclinic_cell<T>> start;

  paper_setup() : start(gdem_test::dense_packing({.n = 300, .phi = 0.62, .seed = 5, .v = 0.0})) {
    sc.pressure = 0.004;
    sc.shear_stress = 0.0016;
    sc.cell_mass = gdem::default_cell_mass<T>(300);
    opt.dt = cal.dt;
    opt.sort_every = 0;
  }
  auto make(const gdem::particles<T>& p, const gdem::triclinic_cell<T>& c) const {
    return gdem::simulation(p, c, gdem::hooke<T>(gdem::to_hooke_params(cal)),
                            gdem::constant_stress<T>(sc), gdem::nested_verlet_list<T>(0.2, 0.02),
                            opt);
  }
};

template <class A, class B>
void check_same_state(const A& a, const B& b) {
  REQUIRE(a.state().size() == b.state().size());
  for (std::size_t i = 0; i < a.state().size(); ++i) {
    CHECK(a.state().id[i] == b.state().id[i]);
    CHECK(a.state().s[i] == b.state().s[i]);
    CHECK(a.state().v[i] == b.state().v[i]);
    CHECK(a.state().w[i] == b.state().w[i]);
  }
  CHECK(a.cell().h() == b.cell().h());
  CHECK(a.ensemble().cell_momentum() == b.ensemble().cell_momentum());
}

/// Largest distance between the same particle's positions in two runs (nearest images in a's
/// cell), in diameters.
template <class A, class B>
T max_deviation(const A& a, const B& b) {
  T m = 0;
  for (std::size_t i = 0; i < a.state().size(); ++i) {
    const vec3 d = a.cell().to_real(a.state().s[i]) - b.cell().to_real(b.state().s[i]);
    const vec3 ds = a.cell().h_inv() * d;
    m = std::max(m, (a.cell().h() * (ds - ds.array().round().matrix())).norm());
  }
  return m;
}

} // namespace

namespace {
void bitwise_restart(unsigned threads, std::size_t sort_every) {
  CAPTURE(threads);
  CAPTURE(sort_every);
  paper_setup su;
  su.opt.threads = threads;
  su.opt.sort_every = sort_every; // a restart sorts at its rebuild, the same for both runs
  auto a = su.make(su.start.first, su.start.second);
  a.run(600);
  const auto ck = gdem::io::make_checkpoint(a, a.time(), a.step_count());
  REQUIRE(ck.cell_momentum.has_value());
  CHECK(ck.cell_momentum->norm() > 0);
  REQUIRE(ck.contacts.size() > 100);
  REQUIRE(ck.contacts.size() == a.history().active_count());

  temp_file f("restart.txt");
  gdem::io::write_checkpoint(f.path, ck);
  CHECK(slurp(f.path).rfind("gdem_checkpoint 4\n", 0) == 0);
  put(f.path, as_version3(slurp(f.path))); // the approximate restart of format 3
  const auto back = gdem::io::read_checkpoint<T>(f.path);
  REQUIRE(!back.continuation);
  // The round trip through 17 significant digits is exact.
  CHECK(back.time == ck.time);
  CHECK(back.step == ck.step);
  CHECK(back.cell.h() == ck.cell.h());
  CHECK(*back.cell_momentum == *ck.cell_momentum);
  REQUIRE(back.p.size() == ck.p.size());
  for (std::size_t i = 0; i < ck.p.size(); ++i) {
    CHECK(back.p.id[i] == ck.p.id[i]);
    CHECK(back.p.radius[i] == ck.p.radius[i]);
    CHECK(back.p.mass[i] == ck.p.mass[i]);
    CHECK(back.p.inertia[i] == ck.p.inertia[i]);
    CHECK(back.p.s[i] == ck.p.s[i]);
    CHECK(back.p.v[i] == ck.p.v[i]);
    CHECK(back.p.w[i] == ck.p.w[i]);
  }
  REQUIRE(back.contacts.size() == ck.contacts.size());
  for (std::size_t k = 0; k < ck.contacts.size(); ++k) {
    CHECK(back.contacts[k].a == ck.contacts[k].a);
    CHECK(back.contacts[k].b == ck.contacts[k].b);
    CHECK(back.contacts[k].h == ck.contacts[k].h);
  }

  auto b = su.make(back.p, back.cell);
  const auto r = gdem::io::resume(b, back);
  CHECK(r.cell_momentum);
  CHECK(r.contacts == ck.contacts.size());
  // The springs are exactly the file's (the restart's force pass does not re-cap them).
  const auto hr = b.contact_histories();
  REQUIRE(hr.size() == ck.contacts.size());
  for (std::size_t k = 0; k < hr.size(); ++k) {
    CHECK(hr[k].a == ck.contacts[k].a);
    CHECK(hr[k].b == ck.contacts[k].b);
    CHECK(hr[k].h == ck.contacts[k].h);
  }
  // The original, given its own springs the same way, is the same state in the same lists.
  a.set_contact_histories(a.contact_histories());
  const auto ha = a.contact_histories(), hb = b.contact_histories();
  REQUIRE(ha.size() == hb.size());
  for (std::size_t k = 0; k < ha.size(); ++k) {
    CHECK(ha[k].a == hb[k].a);
    CHECK(ha[k].b == hb[k].b);
    CHECK(ha[k].h == hb[k].h);
  }
  CHECK(a.stress() == b.stress());
  auto c = su.make(back.p, back.cell); // a second restart from the same file
  gdem::io::resume(c, back);
  for (int k = 0; k < 300; ++k) {
    a.step();
    b.step();
    c.step();
  }
  check_same_state(b, c);
  CHECK(b.stress() == c.stress());
  check_same_state(a, b);
  CHECK(a.stress() == b.stress());
}
} // namespace

TEST_CASE("a checkpoint keeps every number, and a restart continues the re-evaluated run bitwise") {
  bitwise_restart(1, 0);
  bitwise_restart(2, 8);
}

TEST_CASE("a restart with the springs and the cell momentum follows the uninterrupted run") {
  paper_setup su;
  auto a = su.make(su.start.first, su.start.second);
  a.run(600);
  auto uninterrupted = a;
  temp_file full("full.txt"), bare("bare.txt");
  gdem::io::write_checkpoint(full.path, gdem::io::make_checkpoint(a, a.time(), a.step_count()));
  gdem::io::write_checkpoint(bare.path, a.state(), a.cell(), a.time(), a.step_count());
  CHECK(slurp(bare.path).find("contacts 0\n") != std::string::npos); // version 3: always a section
  const auto ck_full = gdem::io::read_checkpoint<T>(full.path);
  const auto ck_bare = gdem::io::read_checkpoint<T>(bare.path);
  CHECK(!ck_bare.cell_momentum);
  CHECK(ck_bare.contacts.empty());
  auto with = su.make(ck_full.p, ck_full.cell);
  auto without = su.make(ck_bare.p, ck_bare.cell);
  gdem::io::resume(with, ck_full);
  // Without stored springs only the contacts whose damping alone exceeds the Coulomb cap get one.
  CHECK(gdem::io::resume(without, ck_bare).contacts < ck_full.contacts.size() / 4);
  CHECK(without.ensemble().cell_momentum().norm() == 0);
  auto step_all = [&] {
    uninterrupted.step();
    with.step();
    without.step();
  };
  // The first step differs only by its damping forces (v(t) instead of v(t - dt/2), see
  // set_contact_histories); in this transient (pressure relaxing to p_ext) the difference grows,
  // but stays orders of magnitude below that of a restart without springs and cell momentum.
  step_all();
  CHECK(max_deviation(uninterrupted, with) < 1e-5);
  for (int k = 1; k < 200; ++k)
    step_all();
  const T dev_with = max_deviation(uninterrupted, with);
  const T dev_without = max_deviation(uninterrupted, without);
  const T p = uninterrupted.pressure();
  MESSAGE("after 200 steps: max deviation with springs "
          << dev_with << ", without " << dev_without << "; pressure " << p << ", with "
          << with.pressure() << ", without " << without.pressure() << "; contacts "
          << ck_full.contacts.size());
  CHECK(dev_with < 1e-2);
  CHECK(dev_with < 1e-2 * dev_without);
  CHECK(std::abs(with.pressure() - p) < 0.05 * std::abs(without.pressure() - p));
}

TEST_CASE("set_contact_histories refuses bad ids and repeated pairs, and keeps the state") {
  paper_setup su;
  auto a = su.make(su.start.first, su.start.second);
  a.run(50);
  const auto before = a.contact_histories();
  REQUIRE(!before.empty());
  auto untouched = a;
  auto bad = before;
  std::swap(bad[0].a, bad[0].b); // a > b
  CHECK_THROWS_WITH_AS(a.set_contact_histories(bad), doctest::Contains("contact_histories"),
                       gdem::parameter_error);
  bad = before;
  bad[0].b = 300; // no such particle
  CHECK_THROWS_AS(a.set_contact_histories(bad), gdem::parameter_error);
  bad = before;
  bad.push_back(before[0]); // twice
  CHECK_THROWS_WITH_AS(a.set_contact_histories(bad), doctest::Contains("once"),
                       gdem::parameter_error);
  // The refused calls changed nothing: the run goes on (through list updates) as without them.
  const std::size_t refilterings = a.neighbour().inner_rebuild_count();
  for (int k = 0; k < 200; ++k) {
    a.step();
    untouched.step();
  }
  REQUIRE(a.neighbour().inner_rebuild_count() > refilterings);
  check_same_state(a, untouched);
  const auto after = a.contact_histories(), ref = untouched.contact_histories();
  REQUIRE(after.size() == ref.size());
  for (std::size_t k = 0; k < after.size(); ++k)
    CHECK(after[k].h == ref[k].h);
  // A law without history checkpoints no contacts.
  auto [p, c] = gdem_test::dense_packing({.n = 100, .phi = 0.6, .seed = 2});
  gdem::simulation f(p, c, gdem::frictionless<T>({1.0, 0.1}), gdem::fixed_cell<T>{},
                     gdem::verlet_list<T>(0.2), 0.05);
  const auto ckf = gdem::io::make_checkpoint(f, 0.0, 0);
  CHECK(ckf.contacts.empty());
  CHECK(!ckf.cell_momentum);
}

TEST_CASE("a bad checkpoint is refused with its file and line") {
  paper_setup su;
  auto a = su.make(su.start.first, su.start.second);
  a.run(100);
  temp_file good("good.txt"), bad("bad.txt");
  gdem::io::write_checkpoint(good.path, gdem::io::make_checkpoint(a, a.time(), a.step_count()));
  const std::string text = as_version3(slurp(good.path));
  const std::size_t at = text.find("\ncontacts ");
  REQUIRE(at != std::string::npos);
  const std::string head = text.substr(0, at + 1);
  const std::size_t contact_line = lines_in(head) + 1; // line number of the "contacts" line
  auto refused = [&](const std::string& body, const std::string& what) {
    ::refused(bad.path, body, what);
  };
  refused(head + "contacts 1\n7 3 0.1 0 0\n",
          at_line(contact_line + 1) + "contact ids must satisfy");
  refused(head + "contacts 1\n3 300 0.1 0 0\n", "id_a < id_b < N = 300");
  refused(head + "contacts 1\n3 7 nan 0 0\n", at_line(contact_line + 1) + "expected 5 numbers");
  refused(head + "contacts 1\n3 7 0.1 0\n", "expected 5 numbers");
  refused(head + "contacts 2\n3 7 0.1 0 0\n", "unexpected end of file");
  refused(head + "contacts 2\n3 7 0.1 0 0\n3 7 0.2 0 0\n",
          at_line(contact_line + 2) + "contact 3 7 appears twice");
  refused(head + "junk\n", "expected 'contacts <K>' or the end of the file");
  std::string v4 = text;
  v4.replace(0, std::string("gdem_checkpoint 3").size(), "gdem_checkpoint 5");
  refused(v4, "not a gdem checkpoint of version 1 to 4");
  refused(head, "unexpected end of file, expected 'contacts <K>'"); // cut before its contacts
  std::string v2 = head; // version 2: the contacts section is optional
  v2.replace(0, std::string("gdem_checkpoint 3").size(), "gdem_checkpoint 2");
  put(bad.path, v2);
  CHECK(gdem::io::read_checkpoint<T>(bad.path).contacts.empty());
  std::string nan_momentum = text;
  const std::size_t m = nan_momentum.find("cell_momentum ");
  REQUIRE(m != std::string::npos);
  nan_momentum.insert(m + std::string("cell_momentum ").size(), "nan ");
  refused(nan_momentum, at_line(4) + "expected 'cell_momentum");
  // Version 1 has no momentum line.
  std::string v1 = head;
  v1.replace(0, std::string("gdem_checkpoint 2").size(), "gdem_checkpoint 1");
  refused(v1, "expected 'particles <N>'");
  // Comments and blank lines are allowed anywhere.
  put(bad.path, head + "# springs\n\n" + text.substr(at + 1) + "\n# end\n");
  CHECK(gdem::io::read_checkpoint<T>(bad.path).contacts.size() == a.history().active_count());
}

TEST_CASE("a restart without springs still recomputes the forces with the cell momentum") {
  // Frictionless spheres under constant_stress: the damping sees L = P_g / W_g, which the
  // constructor (P_g = 0) did not know.
  paper_setup su;
  auto make = [&](const gdem::particles<T>& p, const gdem::triclinic_cell<T>& c) {
    return gdem::simulation(p, c, gdem::frictionless<T>({1.0, su.cal.gamma_n}),
                            gdem::constant_stress<T>(su.sc), gdem::verlet_list<T>(0.2), su.opt);
  };
  auto a = make(su.start.first, su.start.second);
  a.run(300);
  auto ck = gdem::io::make_checkpoint(a, a.time(), a.step_count());
  ck.continuation.reset(); // the approximate restart of format 3
  CHECK(ck.contacts.empty());
  REQUIRE(ck.cell_momentum);
  auto b = make(ck.p, ck.cell);
  const mat3 at_construction = b.stress();
  const auto r = gdem::io::resume(b, ck);
  CHECK(r.cell_momentum);
  CHECK(r.contacts == 0);
  a.set_contact_histories({});
  CHECK(b.stress() == a.stress());
  CHECK(b.stress() != at_construction);
  for (int k = 0; k < 100; ++k) {
    a.step();
    b.step();
  }
  check_same_state(a, b);
}

TEST_CASE("an ensemble keeps of a given cell momentum what it can evolve") {
  mat3 g;
  g << 1.0, 0.5, -0.25, 9.0, 2.0, 0.125, 7.0, 8.0, 3.0; // lower triangle: ignored
  gdem::stress_control<T> sc;
  sc.cell_mass = 10.0;
  sc.shear_rate = 1e-3;
  gdem::per_component_stress<T> per(sc);
  per.set_cell_momentum(g);
  mat3 upper = g.triangularView<Eigen::Upper>();
  CHECK(per.cell_momentum() == upper);
  gdem::constant_stress<T> coupled(sc);
  coupled.set_cell_momentum(g);
  mat3 want = upper;
  want.diagonal().setConstant(2.0); // the mean of 1, 2, 3: the coupled rule keeps them equal
  CHECK(coupled.cell_momentum() == want);
  gdem::pressure_shear_rate<T> rate(sc);
  rate.set_cell_momentum(g);
  want(0, 1) = 0; // L_xy is imposed
  CHECK(rate.cell_momentum() == want);
  CHECK(rate.velocity_gradient()(0, 1) == sc.shear_rate);
  g(1, 1) = std::numeric_limits<T>::quiet_NaN();
  CHECK_THROWS_AS(per.set_cell_momentum(g), gdem::parameter_error);
}

TEST_CASE("a version-1 checkpoint is still read, and a malformed section is refused") {
  paper_setup su;
  auto a = su.make(su.start.first, su.start.second);
  a.run(100);
  temp_file f("v1.txt");
  gdem::io::write_checkpoint(f.path, gdem::io::make_checkpoint(a, a.time(), a.step_count()));
  const std::string v2 = as_version3(slurp(f.path));
  // Version 1: no cell_momentum line, no contacts section.
  std::string v1 = v2.substr(0, v2.find("\ncontacts ") + 1);
  const std::size_t m = v1.find("cell_momentum ");
  v1.erase(m, v1.find('\n', m) + 1 - m);
  v1.replace(0, std::string("gdem_checkpoint 2").size(), "gdem_checkpoint 1");
  put(f.path, v1);
  const auto ck = gdem::io::read_checkpoint<T>(f.path);
  CHECK(ck.p.size() == a.state().size());
  CHECK(!ck.cell_momentum);
  CHECK(ck.contacts.empty());
  for (std::size_t i = 0; i < ck.p.size(); ++i)
    CHECK(ck.p.s[i] == a.state().s[i]);
  const std::string head = v2.substr(0, v2.find("\ncontacts ") + 1);
  const std::size_t last = lines_in(head); // number of the last line of head
  auto refused = [&](const std::string& body, const std::string& what) {
    ::refused(f.path, body, what);
  };
  refused(head + "contacts -1\n", at_line(last + 1) + "expected 'contacts <K>' with 0 <= K");
  refused(head + "contacts 99999999999999999999\n", at_line(last + 1) + "expected 'contacts <K>'");
  refused(head + "contacts 0\ncontacts 1\n3 7 0.1 0 0\n",
          at_line(last + 2) + "expected 'contacts <K>' or the end");
  refused(head + "contacts 1\n3 7 0.1 0 0 9\n", at_line(last + 2) + "expected 5 numbers");
  refused(head + "contacts 3\n3 7 0.1 0 0\n", at_line(last + 2) + "unexpected end of file");
  refused(head + "contacts 1 2\n", at_line(last + 1) + "expected 'contacts <K>'");
  std::string extra = v2;
  extra.insert(extra.find('\n', extra.find("particles ")), " 5");
  refused(extra, "expected 'particles <N>'");
}

TEST_CASE("subnormal, signed-zero and huge numbers survive a checkpoint round trip bitwise") {
  const double tiny = std::numeric_limits<double>::denorm_min(), big = 1e308;
  const double sub = 2.2250738585072009e-308; // the largest subnormal
  gdem::particles<T> p;
  p.add_with_mass(vec3(tiny, -0.0, 0.5), 1.0, 1.0, vec3(sub, -0.0, big), vec3(-big, 0.0, -tiny));
  p.add_with_mass(vec3(0.25, sub, 0.0), 1.0, big, vec3(-sub, tiny, 0.0), vec3(-0.0, 3 * tiny, 1.0));
  mat3 h;
  h << 10, tiny, -0.0, 0, 10, -sub, 0, 0, 10;
  gdem::io::checkpoint<T> ck{p, gdem::triclinic_cell<T>(h), sub, 7};
  ck.cell_momentum = mat3(mat3::Zero());
  (*ck.cell_momentum)(0, 1) = -0.0;
  (*ck.cell_momentum)(1, 1) = -big;
  ck.contacts.push_back({0, 1, vec3(tiny, -0.0, -big)});
  temp_file f("extreme.txt");
  gdem::io::write_checkpoint(f.path, ck);
  const auto back = gdem::io::read_checkpoint<T>(f.path);
  // Bits, not values: -0.0 == 0.0 would hide a lost sign.
  auto same = [](const auto& a, const auto& b) {
    return std::memcmp(static_cast<const void*>(&a), static_cast<const void*>(&b), sizeof a) == 0;
  };
  REQUIRE(back.p.size() == 2);
  for (std::size_t i = 0; i < 2; ++i) {
    CAPTURE(i);
    CHECK(same(back.p.s[i], p.s[i]));
    CHECK(same(back.p.v[i], p.v[i]));
    CHECK(same(back.p.w[i], p.w[i]));
    CHECK(same(back.p.mass[i], p.mass[i]));
  }
  CHECK(std::signbit(back.p.s[0][1]));
  CHECK(back.p.v[0][0] == sub);
  CHECK(back.p.s[0][0] == tiny);
  CHECK(same(back.time, ck.time));
  CHECK(same(back.cell.h(), ck.cell.h()));
  REQUIRE(back.cell_momentum.has_value());
  CHECK(same(*back.cell_momentum, *ck.cell_momentum));
  REQUIRE(back.contacts.size() == 1);
  CHECK(same(back.contacts[0].h, ck.contacts[0].h));
  // Written by hand: a leading '+' is read, a value out of range is refused.
  std::string text = slurp(f.path);
  const std::size_t at = text.find("time ") + 5;
  put(f.path, text.substr(0, at) + "+" + text.substr(at));
  CHECK(gdem::io::read_checkpoint<T>(f.path).time == sub);
  refused(f.path, text.substr(0, at) + "1e309 step 7" + text.substr(text.find('\n', at)),
          at_line(2) + "expected 'time <t> step <n>'");
}
