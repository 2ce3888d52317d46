// build/bin/silo: the stages of the silo pipeline. The command line is CLI11's; docs/cli.md is made
// from the help this file prints (tests/python/test_cli.py checks that the two agree).
#include <omp.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <unistd.h>
#include <vector>

#include "geometry/obstacle.hpp"
#include "io/output.hpp"
#include "stages/progress.hpp"
#include <sched.h>

#include <nlohmann/json.hpp>

#include "silo_revision.hpp"  // generated at build time (solver/cmake/git_revision.cmake)
#include "core/simulation.hpp"
#include "stages/stages.hpp"

using namespace silo;

namespace {

// `silo --version`: the version, the git revision of the build (", dirty" when tracked files differed
// from it), the copies of the pair pass's law and of the per-grain visit the loader picked and the pair test's
// (solver/src/core/forces.cpp; the same bits on each).
std::string version_line() {
  return std::string("silo ") + SILO_VERSION + " (git " + SILO_REVISION + ") (contact law on " + silo::law_copy() +
         ", per-grain visit on " + silo::visit_copy() + ", pair test " + silo::pair_test_copy() + ")";
}

// The options, each with its value's name and its help; every command takes a subset.
struct OptionSpec {
  const char* name;
  const char* value;
  const char* help;
};
const OptionSpec option_specs[] = {
    {"scene", "FILE", "scene file (YAML, docs/scene.md)"},
    {"state", "FILE", "input state file (written by an earlier stage)"},
    {"out", "FILE", "state file to write"},
    {"frames-out", "FILE", "sample-set file to write (H5MD, docs/output-format.md)"},
    {"frames", "N", "frames per sample set, N >= 1 (overrides sample.frames)"},
    {"frame-interval", "K", "steps between frames, K >= 1 (overrides sample.frame_interval)"},
    {"snapshot-every", "M", "a full snapshot every M frames, 0 = none (overrides sample.snapshot_every)"},
    {"steps", "N", "steps to run, N >= 1"},
    {"threads", "N", "OpenMP threads, 1 to 1024 (default: OMP_NUM_THREADS or all cores);\nthe results do not depend on it"},
    {"format", "text|json", "what check prints: text (default) or one JSON object (collision times for scripts)"},
};

struct CommandSpec {
  const char* name;
  const char* summary;  // one line, in `silo --help`
  const char* details;  // below the options, in `silo NAME --help`
  std::vector<std::string> required, optional;
};
const CommandSpec command_specs[] = {
    {"fill", "place the scene's grains in the closed silo and settle them",
     "Places grains.count grains on a loose lattice in the closed silo (base closed over the aperture) and\n"
     "settles them until the mean kinetic energy per grain is below fill.kinetic_energy_per_grain; prints\n"
     "the fill height and the maximum overlap. The scene's obstacle (if any) is in place during the fill.",
     {"scene", "out"},
     {"threads"}},
    {"equilibrate", "open the outlet and run until the flow is steady",
     "Opens the outlet and runs until steady (scene section equilibrate:), discarding the transient. If the\n"
     "state was made with a different obstacle (e.g. a fill without obstacle), the new obstacle is carved in:\n"
     "grains overlapping it are moved, without velocity, onto free lattice sites above the free surface, so\n"
     "the grain count is kept. Any other difference between the state's scene and the given scene is an error.",
     {"scene", "state", "out"},
     {"threads"}},
    {"sample", "run one sample set; write its frames (H5MD) and the state",
     "Runs N frames of K steps each and writes one sample set (H5MD, docs/output-format.md) and the state to\n"
     "continue from. Ten calls in a row, each from the state the last wrote, give ten consecutive sets.\n"
     "The options --frames, --frame-interval and --snapshot-every override the scene's sample: values.",
     {"scene", "state", "out", "frames-out"},
     {"frames", "frame-interval", "snapshot-every", "threads"}},
    {"run", "plain steps, no output but the state; prints ns_per_particle_step",
     "Runs N steps from the state (for benchmarks) and writes the state to --out if given. The last line\n"
     "printed is: seconds=S steps=N grains=G threads=T ns_per_particle_step=X",
     {"scene", "state", "steps"},
     {"out", "threads"}},
    {"check", "validate a scene; print t_c, e_n, steps per collision, the effects",
     "Validates the scene (keys, ranges, whether the grains fit) and prints the collision time and\n"
     "restitution of every kind of contact (grain-grain, each surface, the obstacle; the contact law's own),\n"
     "the steps per stiffest collision, the effects the scene switches on, the obstacle's bumps and the\n"
     "memory the fill and a sample set need (refused, with the estimate, where the machine has less). With\n"
     "--format json: one JSON object (scene, law, contacts, stiffest, memory), which the pipeline's scripts read.",
     {"scene"},
     {"format"}},
    {"info", "print a JSON summary of a state file",
     "Prints one JSON object: grains, step, time, stage, fill height, maximum overlap, outflow.",
     {"state"},
     {"threads"}},
};

const char* global_footer =
    "Each command's options: silo COMMAND --help. An option's value follows it (--out FILE) or an equals\n"
    "sign (--out=FILE); an option given twice is refused.\n"
    "Outputs are written to a unique temporary file beside the final name and renamed when complete; an\n"
    "output naming an input or another output is refused before anything runs.\n"
    "Exit status: 0 success, 1 failure during the run (instability, I/O), 2 bad input (scene, state,\n"
    "command line).";

// What the command line asked for: the command and each option given, by name (without the dashes).
struct Args {
  std::string command;
  std::map<std::string, std::string> opt;
  bool has(const std::string& k) const { return opt.count(k) != 0; }
  const std::string& at(const std::string& k) const { return opt.at(k); }
};

// An integer option in [min_value, max_value]; refuses text, overflow and values out of range.
long number(const Args& a, const std::string& k, long min_value, long max_value = std::numeric_limits<long>::max()) {
  const std::string& v = a.at(k);
  char* end = nullptr;
  errno = 0;
  const long x = std::strtol(v.c_str(), &end, 10);
  const bool range = errno == ERANGE || x < min_value || x > max_value;
  if (v.empty() || *end != '\0' || range)
    throw InputError("option --" + k + ": expected an integer from " + std::to_string(min_value) + " to " +
                     std::to_string(max_value) + ", got '" + v + "'");
  return x;
}

// The integer options: name, lowest and highest value.
struct IntegerSpec {
  const char* name;
  long min_value, max_value;
};
const IntegerSpec integer_specs[] = {
    {"frames", 1, std::numeric_limits<long>::max()},
    {"frame-interval", 1, std::numeric_limits<long>::max()},
    {"snapshot-every", 0, std::numeric_limits<long>::max()},
    {"steps", 1, std::numeric_limits<long>::max()},
    {"threads", 1, 1024},
};

bool listed(const std::vector<std::string>& names, const char* name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}
bool requires(const CommandSpec& c, const char* option) { return listed(c.required, option); }
bool takes(const CommandSpec& c, const char* option) { return requires(c, option) || listed(c.optional, option); }

// The command line of `silo`; `silo --help` and `silo COMMAND --help` are made from it.
class CommandLine {
 public:
  CommandLine() : app_("silo: discrete-element silo with an obstacle (linear spring-dashpot with tangential history)", "silo") {
    app_.get_formatter()->column_width(30);
    app_.get_formatter()->label("SUBCOMMAND", "COMMAND");
    app_.set_help_flag("-h,--help", "this help (silo COMMAND --help: that command's)");
    app_.set_version_flag("-V,--version", version_line,
                          "the version, the git revision of the build (\", dirty\": with\nuncommitted changes) and "
                          "the vector units of the contact law");
    app_.footer(synopsis() + "\n" + global_footer);
    // Unknown arguments are kept by CLI11 and refused below by name, before a missing option is named
    // (CLI11 would report a missing --scene before the unknown option that was probably meant for it).
    app_.allow_extras();
    app_.require_subcommand(0, 1);  // none is refused below, with its message
    for (const CommandSpec& c : command_specs) {
      CLI::App* sub = app_.add_subcommand(c.name, c.summary);
      sub->group("Commands");
      sub->footer(c.details);
      sub->set_help_flag("-h,--help", "this help");
      sub->allow_extras();
      for (const OptionSpec& o : option_specs) {
        if (!takes(c, o.name)) continue;
        const bool required = requires(c, o.name);
        std::string& value = values_[c.name][o.name];
        CLI::Option* opt = sub->add_option(std::string("--") + o.name, value, o.help);
        opt->type_name(o.value)->option_text(std::string(o.value) + (required ? " REQUIRED" : ""));
        // Every occurrence is counted, so that a second one is refused by name below.
        opt->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
        options_[c.name].push_back({o.name, opt, required});
      }
    }
  }

  // One line per command, made from the tables above (wrapped at 100 columns):
  //   silo fill        --scene FILE --out FILE [--threads N]
  static std::string synopsis() {
    std::string text = "Synopsis:\n";
    for (const CommandSpec& c : command_specs) {
      std::string line = "  silo " + std::string(c.name) + std::string(12 - std::strlen(c.name), ' ');
      const size_t indent = line.size();
      size_t width = line.size();
      for (const OptionSpec& o : option_specs) {
        if (!takes(c, o.name)) continue;
        const bool required = requires(c, o.name);
        const std::string word = std::string(required ? "" : "[") + "--" + o.name + " " + o.value + (required ? "" : "]");
        if (width + 1 + word.size() > 100) {
          line += "\n" + std::string(indent, ' ');
          width = indent;
        } else if (width > indent) {
          line += ' ';
          ++width;
        }
        line += word;
        width += word.size();
      }
      text += line + "\n";
    }
    return text;
  }

  // Throws CLI::ParseError (help and version included: CLI::Success) or InputError.
  Args parse(int argc, char** argv) {
    if (argc < 2) throw InputError("no command given (silo --help lists them)");
    app_.parse(argc, argv);
    const std::vector<std::string> before = app_.remaining();  // arguments not taken before the command
    if (app_.get_subcommands().empty()) {
      if (before.empty()) throw InputError("no command given (silo --help lists them)");
      if (before[0].rfind("-", 0) == 0) throw InputError("unknown option " + option_name(before[0]) + " (silo --help lists them)");
      throw InputError("unknown command '" + before[0] + "' (silo --help lists them)");
    }
    Args a;
    CLI::App* sub = app_.get_subcommands().at(0);
    a.command = sub->get_name();
    const std::string prefix = "silo " + a.command + ": ";
    std::vector<std::string> extra = before;
    for (const std::string& x : sub->remaining()) extra.push_back(x);
    if (!extra.empty()) {
      if (extra[0].rfind("-", 0) == 0)
        throw InputError(prefix + "unknown option " + option_name(extra[0]) + " (silo " + a.command + " --help lists them)");
      throw InputError(prefix + "unexpected argument '" + extra[0] + "'");
    }
    for (const Declared& o : options_.at(a.command)) {
      if (o.option->count() > 1) throw InputError(prefix + "option --" + o.name + " given twice");
      if (o.option->count() == 1) a.opt[o.name] = values_.at(a.command).at(o.name);
    }
    for (const Declared& o : options_.at(a.command))
      if (o.required && !a.has(o.name)) throw InputError(prefix + "missing option --" + o.name);
    return a;
  }

  // The command a failed parse had reached ("" for none), to name it in the message.
  std::string command_reached() const {
    const auto subs = app_.get_subcommands();
    return subs.empty() ? "" : subs.front()->get_name();
  }

  // Prints the help or the version a CLI::Success asks for; returns the exit status.
  int exit(const CLI::Error& e) { return app_.exit(e); }

 private:
  CLI::App app_;
  std::map<std::string, std::map<std::string, std::string>> values_;
  struct Declared {
    std::string name;
    CLI::Option* option;
    bool required;
  };
  std::map<std::string, std::vector<Declared>> options_;  // in the order of option_specs

  static std::string option_name(const std::string& arg) { return arg.substr(0, arg.find('=')); }
};

// libgomp's threads spin 300 000 times at every barrier before they sleep: with another job on the
// cores, each of a step's barriers burns whole time slices (2 threads ran at 21 736 ns per
// particle-step against 85 for one). A bounded spin keeps the idle-machine speed and yields to a
// competing job (docs/performance.md). libgomp reads its environment when it is loaded, before main(),
// so the solver sets it and starts itself again; a user's OMP_WAIT_POLICY or GOMP_SPINCOUNT is kept.
void bound_openmp_spinning(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") || std::getenv("GOMP_SPINCOUNT")) return;
  setenv("GOMP_SPINCOUNT", "10000", 1);
  // With OMP_PROC_BIND, libgomp has already pinned this thread to its first place, and a restarted
  // process inherits that one core: all its threads then shared it (2 threads no faster than 1).
  // Give the restart every place's processors back; it binds its threads afresh.
  if (omp_get_proc_bind() != omp_proc_bind_false && omp_get_num_places() > 0) {
    cpu_set_t cpus;
    CPU_ZERO(&cpus);
    for (int p = 0; p < omp_get_num_places(); ++p) {
      std::vector<int> ids(omp_get_place_num_procs(p));
      omp_get_place_proc_ids(p, ids.data());
      for (int id : ids) CPU_SET(id, &cpus);
    }
    sched_setaffinity(0, sizeof cpus, &cpus);
  }
  execv("/proc/self/exe", argv);  // returns only on failure: then run on with the default waits
}

void print_check(const Scene& s) {
  const Scene::Collision stiff = s.stiffest_collision();
  std::printf("scene %s (%s), contact law %s\n", s.name.c_str(), s.source.c_str(), s.contact.law.c_str());
  for (const auto& i : s.interactions(1.0)) {
    // A law whose collision depends on the speed (Hertz's) is quoted at its impact_speed.
    char at[64] = "";
    if (const double v = i.law->get("impact_speed"); !std::isnan(v)) std::snprintf(at, sizeof at, ", impact speed %g", v);
    std::printf("  %-16s grains of d = 1: t_c = %.6g, e_n = %.6g (m_e = %.6g, R_e = %.6g%s)\n", i.between.c_str(),
                collision_time(*i.law, i.impact), restitution(*i.law, i.impact), i.impact.m_e, i.impact.R_e, at);
  }
  std::printf("  stiffest contact (%s, grains of d = %g): t_c = %.6g, %.1f steps of dt = %g (minimum %g)\n",
              stiff.between.c_str(), s.grains.diameter_min, stiff.t_c, stiff.t_c / s.integration.dt, s.integration.dt,
              s.integration.min_steps_per_collision);
  Simulation sim(s);
  std::printf("  effects: %s\n", sim.effects().describe().c_str());
  if (s.obstacle)
    std::printf("  obstacle: %s, %zu bumps of d = %g, centre at y = %g\n", shape_name(s.obstacle->shape).c_str(),
                sim.obstacle_grains().size(), s.obstacle->bump_diameter, s.obstacle->centre_y());
  const MemoryEstimate m = memory_estimate(s);
  std::string where;
  const double have = available_memory(&where);
  std::printf("  memory: the fill needs about %s, a sample set about %s (%s available: %s)\n", format_bytes(m.fill).c_str(),
              format_bytes(m.sample).c_str(), format_bytes(have).c_str(), where.c_str());
}

// The same as one JSON object: the one place scripts take a collision time or a restitution from.
std::string check_json(const Scene& s) {
  nlohmann::ordered_json j;
  j["scene"] = s.name;
  j["law"] = s.contact.law;
  j["contacts"] = nlohmann::ordered_json::array();
  for (const auto& i : s.interactions(1.0)) {
    nlohmann::ordered_json c;
    c["between"] = i.between;
    c["m_e"] = i.impact.m_e;
    c["R_e"] = i.impact.R_e;
    c["t_c"] = collision_time(*i.law, i.impact);
    c["e_n"] = restitution(*i.law, i.impact);
    for (const auto& [key, value] : i.law->values) c["parameters"][key] = value;
    j["contacts"].push_back(c);
  }
  // Where each surface is (surface.hpp: Plane), for scripts that must place the same walls (the
  // LAMMPS deck): the solver's geometry, not a copy of it.
  j["surfaces"] = nlohmann::ordered_json::array();
  for (const Surface& sf : silo_surfaces(s)) {
    auto v = [](const Vec3& a) { return std::vector<double>{a.x(), a.y(), a.z()}; };
    nlohmann::ordered_json o;
    o["name"] = sf.name;
    o["point"] = v(sf.shape.point);
    o["normal"] = v(sf.shape.normal);
    o["half_aperture"] = sf.shape.half_aperture;
    if (sf.shape.half_aperture > 0) o["across"] = v(sf.shape.across), o["rim_axis"] = v(sf.shape.rim_axis);
    // Its motion along the normal (zero amplitude: still): u(t) = amplitude sin(2 pi frequency t).
    o["motion"] = {{"amplitude", sf.motion.amplitude}, {"frequency", sf.motion.frequency}};
    j["surfaces"].push_back(o);
  }
  // The registered laws and their scene keys (law/laws.hpp): the one list the pipeline's schema and
  // the LAMMPS deck are checked against.
  j["laws"] = nlohmann::ordered_json::array();
  std::apply(
      [&](auto... law) {
        (
            [&](auto l) {
              nlohmann::ordered_json o;
              o["name"] = decltype(l)::name;
              for (const auto& p : decltype(l)::parameters) o["parameters"].push_back(p.key);
              j["laws"].push_back(o);
            }(law),
            ...);
      },
      RegisteredLaws{});
  const Scene::Collision stiff = s.stiffest_collision();
  j["stiffest"] = {{"between", stiff.between}, {"diameter", s.grains.diameter_min}, {"t_c", stiff.t_c},
                   {"steps", stiff.t_c / s.integration.dt}, {"min_steps", s.integration.min_steps_per_collision}};
  const MemoryEstimate m = memory_estimate(s);
  j["memory"] = {{"fill_bytes", m.fill}, {"sample_bytes", m.sample}, {"available_bytes", available_memory()}};
  return j.dump(2);
}

#ifdef SILO_FAULT_INJECTION
// The tests' build only (tests/CMakeLists.txt: silo_fault_injection): SILO_TEST_KILL_AT=POINT[:K] stops
// the solver with SIGKILL at the K-th (default first) passage through a write's POINT (output.hpp).
void kill_at_fault_point(const char* point) {
  static long passed = 0;
  const std::string want = std::getenv("SILO_TEST_KILL_AT");
  const size_t colon = want.find(':');
  const long k = colon == std::string::npos ? 1 : std::strtol(want.c_str() + colon + 1, nullptr, 10);
  if (want.substr(0, colon) == point && ++passed == k) std::raise(SIGKILL);
}
#endif

}  // namespace

int main(int argc, char** argv) {
#ifdef SILO_FAULT_INJECTION
  if (std::getenv("SILO_TEST_KILL_AT")) output::set_fault_hook(kill_at_fault_point);
#endif
  // A file-size limit (ulimit -f) makes a write fail with EFBIG, reported like a full disk, instead
  // of killing the solver halfway through a file.
  std::signal(SIGXFSZ, SIG_IGN);
  try {
    CommandLine cli;
    Args a;
    try {
      a = cli.parse(argc, argv);
    } catch (const CLI::Success& e) {
      return cli.exit(e);  // --help (the command's, after a command) or --version, on stdout
    } catch (const CLI::ParseError& e) {
      const std::string command = cli.command_reached(), prefix = command.empty() ? "" : "silo " + command + ": ";
      // Every option takes one value: CLI11's "--scene: 1 required FILE missing" is a value left out.
      const std::string what = e.what();
      if (dynamic_cast<const CLI::ArgumentMismatch*>(&e) && what.rfind("--", 0) == 0 && what.find(':') != std::string::npos)
        throw InputError(prefix + "option " + what.substr(0, what.find(':')) + " needs a value");
      throw InputError(prefix + what);
    }
    // Every integer before anything is read or run.
    std::map<std::string, long> n;
    for (const IntegerSpec& i : integer_specs)
      if (a.has(i.name)) n[i.name] = number(a, i.name, i.min_value, i.max_value);
    if (a.has("threads")) omp_set_num_threads((int)n.at("threads"));
    if (a.command != "check" && a.command != "info") bound_openmp_spinning(argv);
    // Benchmarks time a fixed thread count; runs otherwise use one thread where it is faster.
    if (std::getenv("SILO_FIXED_THREADS")) set_adaptive_threads(false);
    // Outputs must not overwrite inputs or each other (checked before anything is read or run).
    std::vector<std::pair<std::string, std::string>> files;
    for (const char* k : {"scene", "state", "out", "frames-out"})
      if (a.has(k)) files.push_back({std::string("--") + k, a.at(k)});
    output::check_distinct(files);
    if (a.command == "info") {
      std::printf("%s\n", state_info_json(a.at("state")).c_str());
      return 0;
    }
    Scene scene = Scene::from_file(a.at("scene"));
    if (a.command == "check") {
      check_feasible(scene);
      const std::string format = a.has("format") ? a.at("format") : "text";
      if (format != "text" && format != "json")
        throw InputError("option --format: expected text or json, got '" + format + "'");
      if (format == "json")
        std::printf("%s\n", check_json(scene).c_str());
      else
        print_check(scene);
    } else if (a.command == "fill") {
      run_fill(scene, a.at("out"));
    } else if (a.command == "equilibrate") {
      run_equilibrate(scene, a.at("state"), a.at("out"));
    } else if (a.command == "sample") {
      if (a.has("frames")) scene.sample.frames = n.at("frames");
      if (a.has("frame-interval")) scene.sample.frame_interval = n.at("frame-interval");
      if (a.has("snapshot-every")) scene.sample.snapshot_every = n.at("snapshot-every");
      scene.check_step_counts();
      run_sample(scene, a.at("state"), a.at("out"), a.at("frames-out"));
    } else if (a.command == "run") {
      const long steps = n.at("steps");
      const double secs = run_steps(scene, a.at("state"), a.has("out") ? a.at("out") : "", steps);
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
