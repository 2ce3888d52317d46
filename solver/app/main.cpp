// build/bin/silo: the stages of the silo pipeline (docs/cli.md).
#include <omp.h>

#include <cstdio>
#include <cstring>
#include <csignal>
#include <cerrno>
#include <limits>
#include <unistd.h>
#include <map>
#include <string>
#include <vector>

#include "output.hpp"
#include "progress.hpp"
#include "simulation.hpp"
#include "stages.hpp"

using namespace silo;

namespace {

const char* usage = R"(silo: discrete-element silo with an obstacle (linear spring-dashpot with tangential history)

usage:
  silo fill        --scene S.yaml --out STATE.h5
  silo equilibrate --scene S.yaml --state IN.h5 --out STATE.h5
  silo sample      --scene S.yaml --state IN.h5 --out STATE.h5 --frames-out SET.h5
                   [--frames N] [--frame-interval K] [--snapshot-every M]
  silo run         --scene S.yaml --state IN.h5 --steps N [--out STATE.h5]
  silo check       --scene S.yaml
  silo info        --state STATE.h5

commands:
  fill         place the scene's grains on a loose lattice in the closed silo and settle them until the
               mean kinetic energy per grain is below fill.kinetic_energy_per_grain
  equilibrate  open the outlet and run until the flow is steady (scene section equilibrate:); carves in
               the scene's obstacle if the state was made without it (grains inside move above the fill)
  sample       run one sample set of N frames, K steps apart; write the frames (H5MD) and the state
  run          plain steps, no output but the state; prints ns_per_particle_step (for benchmarks)
  check        validate a scene; print the collision time, restitution, steps per collision and the
               effects the scene switches on
  info         print a JSON summary of a state file

options:
  --scene FILE         scene file (YAML, docs/scene.md)
  --state FILE         state file to continue from
  --out FILE           state file to write (written to FILE.tmp, then renamed)
  --frames-out FILE    sample-set file to write (H5MD)
  --frames N           frames per sample set (overrides sample.frames)
  --frame-interval K   steps between frames (overrides sample.frame_interval)
  --snapshot-every M   a full snapshot every M frames, 0 = none (overrides sample.snapshot_every)
  --steps N            steps for `run`
  --threads N          OpenMP threads (default: OMP_NUM_THREADS or all cores); results do not depend on it
  -h, --help           this text
  --version            the solver's version and the vector units the contact law's lanes use

exit status: 0 success, 1 failure during the run, 2 bad input.
)";

struct Args {
  std::string command;
  std::map<std::string, std::string> opt;
};

Args parse(int argc, char** argv) {
  static const std::map<std::string, std::vector<std::string>> allowed = {
      {"fill", {"scene", "out", "threads"}},
      {"equilibrate", {"scene", "state", "out", "threads"}},
      {"sample", {"scene", "state", "out", "frames-out", "frames", "frame-interval", "snapshot-every", "threads"}},
      {"run", {"scene", "state", "out", "steps", "threads"}},
      {"check", {"scene"}},
      {"info", {"state", "threads"}},
  };
  Args a;
  if (argc < 2) throw InputError("no command given (silo --help lists them)");
  a.command = argv[1];
  auto it = allowed.find(a.command);
  if (it == allowed.end()) throw InputError("unknown command '" + a.command + "' (silo --help lists them)");
  for (int i = 2; i < argc; ++i) {
    std::string k = argv[i];
    if (k == "-h" || k == "--help") {
      a.opt["help"] = "1";
      continue;
    }
    if (k.rfind("--", 0) != 0) throw InputError("unexpected argument '" + k + "'");
    k = k.substr(2);
    if (std::find(it->second.begin(), it->second.end(), k) == it->second.end())
      throw InputError("silo " + a.command + ": unknown option --" + k);
    if (i + 1 >= argc) throw InputError("option --" + k + " needs a value");
    if (a.opt.count(k)) throw InputError("silo " + a.command + ": option --" + k + " given twice");
    a.opt[k] = argv[++i];
  }
  return a;
}

const std::string& need(const Args& a, const std::string& k) {
  auto it = a.opt.find(k);
  if (it == a.opt.end()) throw InputError("silo " + a.command + ": missing option --" + k);
  return it->second;
}

// An integer option in [min_value, max_value]; refuses text, overflow and values out of range.
long number(const Args& a, const std::string& k, long min_value, long max_value = std::numeric_limits<long>::max()) {
  const std::string& v = need(a, k);
  char* end = nullptr;
  errno = 0;
  const long x = std::strtol(v.c_str(), &end, 10);
  const bool range = errno == ERANGE || x < min_value || x > max_value;
  if (v.empty() || *end != '\0' || range)
    throw InputError("option --" + k + ": expected an integer from " + std::to_string(min_value) + " to " +
                     std::to_string(max_value) + ", got '" + v + "'");
  return x;
}

// libgomp's threads spin 300 000 times at every barrier before they sleep: with another job on the
// cores, each of a step's barriers burns whole time slices (2 threads ran at 21 736 ns per
// particle-step against 85 for one). A bounded spin keeps the idle-machine speed and yields to a
// competing job (docs/performance.md). libgomp reads its environment when it is loaded, before main(),
// so the solver sets it and starts itself again; a user's OMP_WAIT_POLICY or GOMP_SPINCOUNT is kept.
void bound_openmp_spinning(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") || std::getenv("GOMP_SPINCOUNT")) return;
  setenv("GOMP_SPINCOUNT", "10000", 1);
  execv("/proc/self/exe", argv);  // returns only on failure: then run on with the default waits
}

void print_check(const Scene& s) {
  const double m = grain_mass(1.0, s.grains.density);
  const double tc = s.stiffest_collision_time();
  std::printf("scene %s (%s)\n", s.name.c_str(), s.source.c_str());
  std::printf("  mean grain d = 1: t_c = %.6g, e_n = %.6g (pair, m_e = m/2); t_c = %.6g, e_n = %.6g (wall, m_e = m)\n",
              collision_time(s.contact.k_n, s.contact.gamma_n, 0.5 * m), restitution(s.contact.k_n, s.contact.gamma_n, 0.5 * m),
              collision_time(s.contact.k_n, s.contact.gamma_n, m), restitution(s.contact.k_n, s.contact.gamma_n, m));
  std::printf("  stiffest contact (two grains of d = %g): t_c = %.6g, %.1f steps of dt = %g (minimum %g)\n",
              s.grains.diameter_min, tc, tc / s.integration.dt, s.integration.dt, s.integration.min_steps_per_collision);
  Simulation sim(s);
  std::printf("  effects: %s\n", sim.effects().describe().c_str());
  if (s.obstacle)
    std::printf("  obstacle: %zu bumps of d = %g, centre at y = %g\n", sim.obstacle_grains().size(),
                s.obstacle->bump_diameter, s.obstacle->centre_y());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && (!std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "--help"))) {
    std::fputs(usage, stdout);
    return 0;
  }
  if (argc >= 2 && !std::strcmp(argv[1], "--version")) {
    // the clone of the pair pass the loader picks (solver/src/forces.cpp): the same bits on each
    __builtin_cpu_init();
    const char* lanes = __builtin_cpu_supports("avx512f") ? "avx512f" : __builtin_cpu_supports("avx2") ? "avx2" : "sse2";
    std::printf("silo %s (contact law on %s lanes)\n", SILO_VERSION, lanes);
    return 0;
  }
  // A file-size limit (ulimit -f) makes a write fail with EFBIG, reported like a full disk, instead
  // of killing the solver halfway through a file.
  std::signal(SIGXFSZ, SIG_IGN);
  try {
    Args a = parse(argc, argv);
    if (a.opt.count("help")) {
      std::fputs(usage, stdout);
      return 0;
    }
    if (a.opt.count("threads")) omp_set_num_threads((int)number(a, "threads", 1, 1024));
    if (a.command != "check" && a.command != "info") bound_openmp_spinning(argv);
    // Outputs must not overwrite inputs or each other (checked before anything is read or run).
    std::vector<std::pair<std::string, std::string>> files;
    for (const char* k : {"scene", "state", "out", "frames-out"})
      if (a.opt.count(k)) files.push_back({std::string("--") + k, a.opt.at(k)});
    output::check_distinct(files);
    if (a.command == "info") {
      std::printf("%s\n", state_info_json(need(a, "state")).c_str());
      return 0;
    }
    Scene scene = Scene::from_file(need(a, "scene"));
    if (a.command == "check") {
      check_feasible(scene);
      print_check(scene);
    } else if (a.command == "fill") {
      run_fill(scene, need(a, "out"));
    } else if (a.command == "equilibrate") {
      run_equilibrate(scene, need(a, "state"), need(a, "out"));
    } else if (a.command == "sample") {
      if (a.opt.count("frames")) scene.sample.frames = number(a, "frames", 1);
      if (a.opt.count("frame-interval")) scene.sample.frame_interval = number(a, "frame-interval", 1);
      if (a.opt.count("snapshot-every")) scene.sample.snapshot_every = number(a, "snapshot-every", 0);
      scene.check_sample_length();
      run_sample(scene, need(a, "state"), need(a, "out"), need(a, "frames-out"));
    } else if (a.command == "run") {
      const long steps = number(a, "steps", 1);
      const double secs = run_steps(scene, need(a, "state"), a.opt.count("out") ? a.opt.at("out") : "", steps);
      std::printf("seconds=%.6f steps=%ld grains=%ld threads=%d ns_per_particle_step=%.3f\n", secs, steps,
                  scene.grains.count, threads_for(scene.grains.count), 1e9 * secs / (double(steps) * scene.grains.count));
    }
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "silo: error: %s\n", e.what());
    return 2;
  } catch (const RunError& e) {
    std::fprintf(stderr, "silo: run failed: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "silo: run failed: %s\n", e.what());
    return 1;
  }
}
