// Cost as the work grows (issue 19, item 5): ns per particle-step and memory per grain for silos of
// the paper's kind from ~2 000 to ~1 000 000 grains.
//
//   build/bin/bench_scaling --scene bench/scenes/paper-smooth-ho5.yaml
//                           --state build/bench/paper-smooth-ho5.steady.h5 --tiles M
//                           [--steps N] [--warm W] [--threads T]
//
// The wider silo is M copies of the steady state side by side (width M x 50 d, one aperture and one
// obstacle in the middle copy; M = 1 is the state itself). Copies other than the middle one lose the
// grains in and below their aperture (their base is solid there). Not a steady state of the wider
// silo, but the same packing, contacts and motion per grain over the thousand steps timed, which is
// what a cost per particle-step measures. (The small end is a steady state of its own: a shorter
// silo, bench/scenes/paper-smooth-ho5-short.yaml.)
// Memory per grain: the resident memory after the warm-up, the inputs freed (malloc_trim), less the
// process's before anything was read, over the grains.
// Last line: grains=<N> threads=<T> ns_per_particle_step=<x> rss_mb=<m> bytes_per_grain=<b>
#include <malloc.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <string>

#include "core/simulation.hpp"
#include "io/state_io.hpp"
#include "scene/scene.hpp"

using namespace silo;

namespace {

double rss_mb() {  // resident memory of this process, from the kernel
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::atof(line.c_str() + 6) / 1024.0;
  return 0;
}

[[noreturn]] void usage(const std::string& why) {
  std::cerr << "bench_scaling: " << why
            << "\nusage: bench_scaling --scene FILE --state FILE --tiles M [--steps N] [--warm W] [--threads T]\n";
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  std::map<std::string, std::string> opt{{"--steps", "1000"}, {"--warm", "200"}, {"--threads", "1"}};
  for (int a = 1; a < argc; a += 2) {
    if (a + 1 >= argc) usage(std::string(argv[a]) + " needs a value");
    if (!opt.count(argv[a]) && std::strcmp(argv[a], "--scene") && std::strcmp(argv[a], "--state") && std::strcmp(argv[a], "--tiles"))
      usage(std::string("unknown option ") + argv[a]);
    opt[argv[a]] = argv[a + 1];
  }
  for (const char* k : {"--scene", "--state", "--tiles"})
    if (!opt.count(k)) usage(std::string(k) + " is required");
  const int tiles = std::atoi(opt["--tiles"].c_str()), threads = std::atoi(opt["--threads"].c_str());
  const long steps = std::atol(opt["--steps"].c_str()), warm = std::atol(opt["--warm"].c_str());
  if (tiles < 1 || tiles % 2 == 0) usage("--tiles must be odd and >= 1 (the aperture stays in the middle copy)");
  if (steps < 1 || warm < 0 || threads < 1) usage("--steps >= 1, --warm >= 0, --threads >= 1");

  const double rss0 = rss_mb();  // before anything is read: what the process costs without grains
  Scene scene;
  State st;
  try {
    scene = Scene::from_file(opt["--scene"]);
    st = read_state(opt["--state"]);
  } catch (const std::exception& e) {
    std::cerr << "bench_scaling: " << e.what() << "\n";
    return 2;
  }
  const double W = scene.silo.width, half_gap = 0.5 * scene.silo.aperture + scene.grains.diameter_max;
  scene.silo.width = tiles * W;

  // The grains of the copies, ids renumbered copy by copy; the pair histories carried where both grains stay.
  const auto& g = st.grains;
  const size_t n = g.position.size();
  Simulation::GrainState out;
  std::vector<int64_t> new_id(n * tiles, -1);
  for (int c = 0; c < tiles; ++c) {
    const double shift = (c - tiles / 2) * W;
    for (size_t i = 0; i < n; ++i) {
      const Vec3& x = g.position[i];
      if (c != tiles / 2 && std::abs(x.x()) < half_gap && x.y() < scene.grains.diameter_max) continue;
      new_id[c * n + i] = (int64_t)out.position.size();
      out.position.push_back(x + Vec3(shift, 0, 0));
      out.velocity.push_back(g.velocity[i]);
      out.omega.push_back(g.omega[i]);
      out.diameter.push_back(g.diameter[i]);
    }
  }
  std::vector<PairHistory> pairs;
  for (int c = 0; c < tiles; ++c)
    for (const PairHistory& h : st.pairs) {
      if (h.hi >= (int64_t)n) continue;  // obstacle bumps: the middle copy's only; let them re-form
      const int64_t lo = new_id[c * n + h.lo], hi = new_id[c * n + h.hi];
      if (lo >= 0 && hi >= 0) pairs.push_back({std::min(lo, hi), std::max(lo, hi), h.shear});
    }
  const size_t N = out.position.size();
  // Front and rear histories copied with their grains; the side walls' and base's re-form.
  SurfaceHistories surf;
  for (const char* name : {"front", "rear"}) {
    auto it = st.surface_shear.find(name);
    if (it == st.surface_shear.end()) continue;
    auto& h = surf[name];
    h.assign(N, Vec3::Zero());
    for (int c = 0; c < tiles; ++c)
      for (size_t i = 0; i < n; ++i)
        if (new_id[c * n + i] >= 0) h[new_id[c * n + i]] = it->second[i];
  }
  for (const Surface& s : silo_surfaces(scene))
    if (frictional(s.law) && !surf.count(s.name)) surf[s.name].assign(N, Vec3::Zero());

  omp_set_num_threads(threads);
  set_adaptive_threads(false);
  Simulation sim(scene);
  sim.set_grains(out, pairs, surf);
  // The inputs freed and handed back to the kernel: what stays resident is the simulation's own.
  st = State();
  out = Simulation::GrainState();
  std::vector<PairHistory>().swap(pairs);
  std::vector<int64_t>().swap(new_id);
  surf.clear();
  sim.set_outlet_open(true);
  sim.step(warm);
  malloc_trim(0);
  const double rss1 = rss_mb();
  const double t0 = omp_get_wtime();
  sim.step(steps);
  const double seconds = omp_get_wtime() - t0;
  const double ns = 1e9 * seconds / (double(steps) * double(N));
  // Where the time goes (warm-up included, as silo run prints it): which pass grows with the size.
  std::fprintf(stderr, "bench_scaling: %zu grains, %ld rebuilds, %.3g listed pairs per grain\n", N, sim.neighbour_rebuilds(),
               double(sim.neighbour_pairs()) / double(N));
  for (const Simulation::Timing& t : sim.timings())
    std::fprintf(stderr, "  %s: %.2f ns per particle-step\n", t.part.c_str(), 1e9 * t.seconds / (double(warm + steps) * double(N)));
  // The threads the passes used: fewer than asked below the parallel threshold (core/neighbour.hpp).
  std::printf("grains=%zu threads=%d ns_per_particle_step=%.3f rss_mb=%.1f bytes_per_grain=%.0f\n", N, threads_for((long)N), ns,
              rss1, 1e6 * (rss1 - rss0) / double(N));
  return 0;
}
