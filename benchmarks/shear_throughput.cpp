// shear_throughput — macro benchmark (docs/performance.md): constant-volume simple shear of a
// dense, frictional, polydisperse packing with the paper's contact parameters, timed over a fixed
// number of steps, reported in LAMMPS's units (atom-steps/s = N * steps / loop time).
//
// Preparation (skipped with --state FILE when FILE exists; written to FILE otherwise), modelled on
// benchmarks/lammps/shear_prepare.in: random insertion at phi = 0.1, isotropic
// compression at an imposed rate to --phi in --comp-steps steps with frictionless Hooke contacts,
// --relax-steps steps at fixed cell, then --prep-steps steps of shear at --erate with the
// production law (default 78000 steps = strain 3, as bench.sh).
//
// Timed part: exactly --steps steps of gdem::constant_volume(erate) with gdem::hooke
// (calibrate_hooke(mu), dt = 0.02 tc), gdem::verlet_list(skin). Single threaded.
//
//   shear_throughput [--particles N] [--steps S] [--phi 0.58] [--erate 8.68e-4] [--mu 0.3]
//                    [--skin 0.2] [--prep-steps 78000] [--comp-steps 20000] [--relax-steps 5000]
//                    [--seed 4242] [--state FILE]
#include <gdem/gdem.hpp>
#include <gdem/io/checkpoint.hpp>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>

namespace {

using T = double;

struct options {
  std::size_t particles = 2000;
  std::uint64_t steps = 20000;
  T phi = 0.58;
  T erate = 8.68e-4;
  T mu = 0.3;
  T skin = 0.2;
  std::uint64_t prep_steps = 78000;
  std::uint64_t comp_steps = 20000;
  std::uint64_t relax_steps = 5000;
  std::uint64_t seed = 4242;
  std::string state;
  unsigned threads = 1;
  std::size_t sort_every = 8;
  std::string ensemble = "constant_volume";
  std::string neighbour = "nested_verlet_list";
  T inner_skin = 0.02;
  std::array<unsigned, 3> replicate{1, 1, 1}; ///< copies along the cell vectors a, b, c
  std::uint64_t segments = 1;
  std::string lammps_data;
};

[[noreturn]] void usage(const char* msg) {
  std::cerr << "shear_throughput: " << msg
            << "\nusage: shear_throughput [--particles N] [--steps S] [--phi F] [--erate R] "
               "[--mu M] [--skin S] [--prep-steps K] [--comp-steps K] [--relax-steps K] "
               "[--seed K] [--state FILE] [--threads T] [--sort-every K] "
               "[--ensemble constant_volume|constant_stress|pressure_shear_rate] [--replicate K | "
               "KA,KB,KC] "
               "[--neighbour verlet_list|nested_verlet_list] [--inner-skin S] [--segments K] "
               "[--lammps-data FILE]\n";
  std::exit(2);
}

options parse(int argc, char** argv) {
  options o;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--help" || a == "-h")
      usage("help");
    if (k + 1 >= argc)
      usage(("missing value after " + a).c_str());
    const std::string v = argv[++k];
    try {
      if (a == "--particles")
        o.particles = std::stoul(v);
      else if (a == "--steps")
        o.steps = std::stoull(v);
      else if (a == "--phi")
        o.phi = std::stod(v);
      else if (a == "--erate")
        o.erate = std::stod(v);
      else if (a == "--mu")
        o.mu = std::stod(v);
      else if (a == "--skin")
        o.skin = std::stod(v);
      else if (a == "--prep-steps")
        o.prep_steps = std::stoull(v);
      else if (a == "--comp-steps")
        o.comp_steps = std::stoull(v);
      else if (a == "--relax-steps")
        o.relax_steps = std::stoull(v);
      else if (a == "--seed")
        o.seed = std::stoull(v);
      else if (a == "--state")
        o.state = v;
      else if (a == "--threads")
        o.threads = static_cast<unsigned>(std::stoul(v));
      else if (a == "--sort-every")
        o.sort_every = std::stoul(v);
      else if (a == "--ensemble")
        o.ensemble = v;
      else if (a == "--lammps-data")
        o.lammps_data = v;
      else if (a == "--segments")
        o.segments = std::max<std::uint64_t>(1, std::stoull(v));
      else if (a == "--neighbour")
        o.neighbour = v;
      else if (a == "--inner-skin")
        o.inner_skin = std::stod(v);
      else if (a == "--replicate") {
        // K (K^3 copies) or KA,KB,KC (copies along each cell vector, e.g. 5,5,4: 100 x N)
        std::array<unsigned long, 3> k{};
        std::size_t used = 0;
        k[0] = std::stoul(v, &used);
        if (used == v.size())
          k[1] = k[2] = k[0];
        else {
          char c1 = 0, c2 = 0;
          std::istringstream in(v);
          if (!(in >> k[0] >> c1 >> k[1] >> c2 >> k[2]) || c1 != ',' || c2 != ',' || !in.eof())
            usage(("bad value '" + v + "' for --replicate (K or KA,KB,KC)").c_str());
        }
        for (int q = 0; q < 3; ++q) {
          if (k[q] < 1 || k[q] > 64)
            usage("--replicate: each factor must be in [1, 64]");
          o.replicate[q] = static_cast<unsigned>(k[q]);
        }
      } else
        usage(("unknown option " + a).c_str());
    } catch (const std::logic_error&) {
      usage(("bad value '" + v + "' for " + a).c_str());
    }
  }
  if (o.particles < 2 || o.comp_steps < 1)
    usage("need --particles >= 2 and --comp-steps >= 1");
  return o;
}

/// KA x KB x KC periodic copies of a state (along the cell vectors): the same local structure at
/// KA KB KC times the size (for the per-particle cost scaling). Peculiar velocities are copied,
/// consistent with Lees–Edwards images.
gdem::io::checkpoint<T> replicate(const gdem::io::checkpoint<T>& ck,
                                  const std::array<unsigned, 3>& k) {
  gdem::io::checkpoint<T> out;
  const gdem::vec3<T> kk(k[0], k[1], k[2]);
  out.cell.reset(ck.cell.h() * kk.asDiagonal());
  for (unsigned a = 0; a < k[0]; ++a)
    for (unsigned b = 0; b < k[1]; ++b)
      for (unsigned c = 0; c < k[2]; ++c)
        for (std::size_t i = 0; i < ck.p.size(); ++i) {
          const gdem::vec3<T> s = (ck.p.s[i] + gdem::vec3<T>(a, b, c)).cwiseQuotient(kk);
          out.p.add_with_mass(s, 2 * ck.p.radius[i], ck.p.mass[i], ck.p.v[i], ck.p.w[i]);
        }
  return out;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Random insertion, frictionless compression to phi, relaxation, shear with the production law.
gdem::io::checkpoint<T> prepare(const options& o, const gdem::hooke_calibration<T>& cal) {
  const auto t0 = std::chrono::steady_clock::now();
  auto [p, cell] = gdem::random_packing<T>(
      {.particles = o.particles, .volume_fraction = T(0.1), .seed = o.seed});
  const T phi0 = p.total_solid_volume() / cell.volume();
  // phi(t) = phi0 exp(3 rate t): the rate that lands on o.phi after comp_steps steps.
  const T rate = std::log(o.phi / phi0) / (3 * T(o.comp_steps) * cal.dt);
  auto cal0 = cal;
  cal0.mu_s = 0;
  gdem::simulation comp(std::move(p), std::move(cell), gdem::hooke<T>(gdem::to_hooke_params(cal0)),
                        gdem::imposed_rate<T>(-rate * gdem::mat3<T>::Identity()),
                        gdem::verlet_list<T>(o.skin), cal.dt);
  comp.run(o.comp_steps);
  comp.ensemble().set_velocity_gradient(gdem::mat3<T>::Zero());
  comp.run(o.relax_steps);
  std::cout << "# prepared: compression " << o.comp_steps << " + relaxation " << o.relax_steps
            << " steps (mu = 0): phi = " << comp.solid_volume_fraction()
            << ", p = " << comp.pressure() << "\n";
  gdem::simulation shear(comp.state(), comp.cell(), gdem::hooke<T>(gdem::to_hooke_params(cal)),
                         gdem::constant_volume<T>(o.erate), gdem::verlet_list<T>(o.skin), cal.dt);
  shear.run(o.prep_steps);
  std::cout << "# prepared: shear " << o.prep_steps << " steps (strain "
            << o.erate * cal.dt * T(o.prep_steps) << ", mu = " << o.mu
            << "): p = " << shear.pressure()
            << ", mu_eff = -sxy/p = " << -shear.stress()(0, 1) / shear.pressure()
            << ", Z = " << 2.0 * double(shear.contact_count()) / double(o.particles) << " in "
            << seconds_since(t0) << " s\n";
  return {shear.state(), shear.cell(), T(0), 0};
}

template <class Nb>
std::size_t inner_rebuilds(const Nb& nb) {
  if constexpr (requires { nb.inner_rebuild_count(); })
    return nb.inner_rebuild_count();
  else
    return nb.rebuild_count();
}

/// The state of a LAMMPS data file (`write_data` of the anchor deck's restart: atom_style
/// sphere, triclinic box, Velocities with angular velocities), so that both codes can time the
/// same configuration. LAMMPS's velocities under `fix deform ... remap v` include the streaming
/// profile erate (y - ylo) along x; gdem's are peculiar: v' = v - erate (y - ylo) e_x. Contact
/// histories are not in the file (they start at zero).
gdem::io::checkpoint<T> read_lammps_data(const std::string& path, T erate) {
  std::ifstream in(path);
  if (!in)
    usage(("cannot open " + path).c_str());
  std::string line;
  std::size_t n = 0;
  T lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0}, xy = 0, xz = 0, yz = 0;
  struct atom {
    T d, rho, x, y, z;
    gdem::vec3<T> v = gdem::vec3<T>::Zero(), w = gdem::vec3<T>::Zero();
  };
  std::map<long, atom> atoms;
  std::string section;
  while (std::getline(in, line)) {
    const auto hash = line.find('#');
    const std::string body = line.substr(0, hash);
    std::istringstream ls(body);
    if (body.find("atoms") != std::string::npos && section.empty())
      ls >> n;
    else if (body.find("xlo xhi") != std::string::npos)
      ls >> lo[0] >> hi[0];
    else if (body.find("ylo yhi") != std::string::npos)
      ls >> lo[1] >> hi[1];
    else if (body.find("zlo zhi") != std::string::npos)
      ls >> lo[2] >> hi[2];
    else if (body.find("xy xz yz") != std::string::npos)
      ls >> xy >> xz >> yz;
    else if (body.rfind("Atoms", 0) == 0 || body.rfind("Velocities", 0) == 0)
      section = body.substr(0, body.find(' '));
    else if (!section.empty()) {
      long id = 0;
      if (!(ls >> id))
        continue;
      if (section == "Atoms") {
        int type = 0;
        atom a;
        ls >> type >> a.d >> a.rho >> a.x >> a.y >> a.z;
        atoms[id] = a;
      } else if (section == "Velocities") {
        atom& a = atoms[id];
        ls >> a.v[0] >> a.v[1] >> a.v[2] >> a.w[0] >> a.w[1] >> a.w[2];
      }
    }
  }
  if (n == 0 || atoms.size() != n)
    usage(("malformed LAMMPS data file " + path).c_str());
  gdem::mat3<T> h;
  h << hi[0] - lo[0], xy, xz, 0, hi[1] - lo[1], yz, 0, 0, hi[2] - lo[2];
  gdem::io::checkpoint<T> ck{gdem::particles<T>{}, gdem::triclinic_cell<T>(h), T(0), 0};
  for (const auto& [id, a] : atoms) {
    const gdem::vec3<T> r(a.x - lo[0], a.y - lo[1], a.z - lo[2]);
    gdem::vec3<T> v = a.v;
    v[0] -= erate * r[1];
    ck.p.add(gdem::triclinic_cell<T>::wrap(ck.cell.to_reduced(r)), a.d, a.rho, v, a.w);
  }
  return ck;
}

/// Time o.steps steps of the prepared state under ensemble `ens`.
template <class Ens, class Nb>
void measure(gdem::io::checkpoint<T> ck, const options& o, const gdem::hooke_calibration<T>& cal,
             const Ens& ens, const Nb& nb) {
  const std::size_t n = ck.p.size();
  gdem::step_options<T> so;
  so.dt = cal.dt;
  so.threads = o.threads;
  so.sort_every = o.sort_every;
  gdem::simulation sim(std::move(ck.p), std::move(ck.cell),
                       gdem::hooke<T>(gdem::to_hooke_params(cal)), ens, nb, so);
  const T phi = sim.solid_volume_fraction();
  const std::size_t rebuilds0 = sim.neighbour().rebuild_count();
  const std::size_t inner0 = inner_rebuilds(sim.neighbour());
  std::size_t tests0 = 0;
  if constexpr (requires { nb.displacement_tests(); })
    tests0 = sim.neighbour().displacement_tests();
  const std::size_t flips0 = sim.flip_count();
  sim.enable_timings(true);
  sim.reset_timings();
  const std::clock_t c0 = std::clock();
  const auto t0 = std::chrono::steady_clock::now();
  // Optionally time the run in segments and report the fastest one as well: on a shared host
  // (virtual machines) the fastest segment is the least disturbed estimate of the code's speed.
  // The mean contact number over the timed steps sets the work per particle-step (a snapshot of
  // Z swings widely near this state point), so it is reported with the speed.
  double best_segment = 0, contact_sum = 0;
  const std::uint64_t seg =
      std::max<std::uint64_t>(1, o.steps / std::max<std::uint64_t>(1, o.segments));
  for (std::uint64_t done = 0; done < o.steps; done += seg) {
    const auto ts = std::chrono::steady_clock::now();
    const std::uint64_t k = std::min(seg, o.steps - done);
    for (std::uint64_t q = 0; q < k; ++q) {
      sim.step();
      contact_sum += double(sim.contact_count());
    }
    best_segment = std::max(best_segment, double(n) * double(k) / seconds_since(ts));
  }
  const double loop = seconds_since(t0);
  const double z_mean =
      2.0 * contact_sum / (double(n) * double(std::max<std::uint64_t>(1, o.steps)));
  // CPU use as LAMMPS reports it: below 100% means the process was descheduled (shared machine).
  const double cpu_pct = 100.0 * double(std::clock() - c0) / CLOCKS_PER_SEC / loop;
  const auto& tm = sim.timings();
  const std::size_t rebuilds = sim.neighbour().rebuild_count() - rebuilds0;
  const std::size_t inner = inner_rebuilds(sim.neighbour()) - inner0;
  const double atom_steps = double(n) * double(o.steps) / loop;
  const double integ = tm.total - tm.neighbour - tm.forces - tm.ensemble;
  auto pct = [&](double x) { return 100.0 * x / loop; };
  std::printf("# gdem shear_throughput: N = %zu, phi = %.4f, erate = %.4g, mu = %.3g, skin = %.3g, "
              "dt = %.7g (0.02 tc), hooke, %s, %s, %u thread(s), sort every %zu builds\n",
              n, phi, o.erate, o.mu, o.skin, cal.dt, Nb::name, Ens::name, o.threads, o.sort_every);
  if constexpr (requires { nb.inner_skin(); })
    std::printf("# inner skin = %.3g: %zu inner-list refilterings (every %.1f steps), %zu pairs "
                "in the outer list\n",
                nb.inner_skin(), inner, inner ? double(o.steps) / double(inner) : 0.0,
                sim.neighbour().outer_pairs().size());
  std::printf("Loop time of %.6g s for %llu steps with %zu atoms\n", loop,
              static_cast<unsigned long long>(o.steps), n);
  std::printf("atom-steps/s = %.6e   (%.1f%% CPU use)\n", atom_steps, cpu_pct);
  if (o.segments > 1)
    std::printf("fastest of %llu segments: atom-steps/s = %.6e\n",
                static_cast<unsigned long long>(o.segments), best_segment);
  std::printf("neighbour rebuilds = %zu (every %.1f steps), flips = %zu, pairs in list = %zu, "
              "contacts = %zu (Z = %.3f), p = %.6g, mu_eff = %.4f\n",
              rebuilds, rebuilds ? double(o.steps) / double(rebuilds) : 0.0,
              sim.flip_count() - flips0, sim.pairs().size(), sim.contact_count(),
              2.0 * double(sim.contact_count()) / double(n), sim.pressure(),
              -sim.stress()(0, 1) / sim.pressure());
  std::printf("mean Z over the timed steps = %.3f\n", z_mean);
  if constexpr (requires { nb.displacement_tests(); })
    std::printf("list tests: %zu displacement passes in %llu steps (the declared motion bound "
                "decided the other updates)\n",
                sim.neighbour().displacement_tests() - tests0,
                static_cast<unsigned long long>(o.steps));
  if (o.threads > 1) {
    std::printf("threads: force pass in %zu parts taken as threads come free; %.2f%% of the "
                "loop's thread time waited for the slowest thread in the force loop\n",
                sim.force_parts(), 100.0 * tm.force_wait / (loop * double(o.threads)));
    if (tm.parted_contacts > 0)
      std::printf("threads: %.1f%% of the contacts' second-particle forces deferred to another "
                  "part's bucket (the rest written directly)\n",
                  100.0 * double(tm.deferred_contacts) / double(tm.parted_contacts));
    const auto& blocks = sim.force_blocks();
    if (blocks.size() > 1) {
      std::printf("threads: parts owned per thread at the end:");
      for (std::size_t t = 0; t + 1 < blocks.size(); ++t)
        std::printf(" %zu", blocks[t + 1] - blocks[t]);
      std::printf(" (they follow the shares the threads take: unequal means unequal cores)\n");
    }
  }
  std::printf("time split (%% of loop): forces %.2f  neighbour %.2f  integration %.2f  "
              "ensemble+stress %.2f  untimed %.2f\n",
              pct(tm.forces), pct(tm.neighbour), pct(integ), pct(tm.ensemble),
              pct(loop - tm.total));
  std::printf("neighbour split (%% of loop): lists %.2f (rebuild tests, builds, refilterings)  "
              "bookkeeping %.2f (histories, grouping, part plan, sorts)\n",
              pct(tm.neighbour_lists), pct(tm.neighbour - tm.neighbour_lists));
  std::printf(
      "RESULT N=%zu steps=%llu loop_s=%.6g atom_steps_per_s=%.6e best_segment=%.6e rebuilds=%zu "
      "forces_pct=%.2f neigh_pct=%.2f integ_pct=%.2f ensemble_pct=%.2f Z=%.3f Z_mean=%.3f "
      "cpu_pct=%.1f\n",
      n, static_cast<unsigned long long>(o.steps), loop, atom_steps, best_segment, rebuilds,
      pct(tm.forces), pct(tm.neighbour), pct(integ), pct(tm.ensemble),
      2.0 * double(sim.contact_count()) / double(n), z_mean, cpu_pct);
}

template <class Ens>
void measure(gdem::io::checkpoint<T> ck, const options& o, const gdem::hooke_calibration<T>& cal,
             const Ens& ens) {
  if (o.neighbour == "verlet_list")
    measure(std::move(ck), o, cal, ens, gdem::verlet_list<T>(o.skin));
  else if (o.neighbour == "nested_verlet_list")
    measure(std::move(ck), o, cal, ens, gdem::nested_verlet_list<T>(o.skin, o.inner_skin));
  else
    usage("unknown --neighbour");
}

} // namespace

int main(int argc, char** argv) {
  try {
    const options o = parse(argc, argv);
    const auto cal = gdem::calibrate_hooke<T>(o.mu);
    gdem::io::checkpoint<T> ck;
    if (!o.lammps_data.empty()) {
      ck = read_lammps_data(o.lammps_data, o.erate);
      std::cout << "# loaded LAMMPS data " << o.lammps_data << " (" << ck.p.size()
                << " particles, histories start at zero)\n";
      if (ck.p.size() != o.particles)
        usage("--particles does not match the LAMMPS data file");
    } else if (!o.state.empty() && std::filesystem::exists(o.state)) {
      ck = gdem::io::read_checkpoint<T>(o.state);
      std::cout << "# loaded state " << o.state << " (" << ck.p.size() << " particles)\n";
      if (ck.p.size() != o.particles)
        usage("--particles does not match the state file");
    } else {
      ck = prepare(o, cal);
      if (!o.state.empty()) {
        gdem::io::write_checkpoint(o.state, ck.p, ck.cell, T(0), 0);
        std::cout << "# wrote state " << o.state << "\n";
      }
    }
    if (o.replicate != std::array<unsigned, 3>{1, 1, 1}) {
      ck = replicate(ck, o.replicate);
      std::cout << "# replicated " << o.replicate[0] << " x " << o.replicate[1] << " x "
                << o.replicate[2] << " times: " << ck.p.size() << " particles\n";
    }
    if (o.ensemble == "constant_volume")
      measure(std::move(ck), o, cal, gdem::constant_volume<T>(o.erate));
    else if (o.ensemble == "pressure_shear_rate") {
      gdem::stress_control<T> sc{1e-4, 0, 0, o.erate};
      gdem::pressure_shear_rate<T> e(sc);
      e.for_particles(ck.p.size());
      measure(std::move(ck), o, cal, e);
    } else if (o.ensemble == "constant_stress") {
      gdem::stress_control<T> sc{1e-4, 0.45e-4, 0, 0};
      gdem::constant_stress<T> e(sc);
      e.for_particles(ck.p.size());
      measure(std::move(ck), o, cal, e);
    } else
      usage("unknown --ensemble");
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "shear_throughput: " << e.what() << "\n";
    return 1;
  }
}
