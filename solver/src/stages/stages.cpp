#include "stages/stages.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <unistd.h>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "io/h5.hpp"
#include "geometry/obstacle.hpp"
#include "stages/progress.hpp"
#include "io/sample_writer.hpp"
#include "io/state_io.hpp"

namespace silo {

namespace {

void log(const std::string& s) {
  std::fprintf(stderr, "%s\n", s.c_str());
  std::fflush(stderr);
}

// Durations fit the step counter: Scene::check_step_counts.
long steps_for(double time, double dt) { return std::max(1L, std::lround(time / dt)); }

// Free lattice sites, a hexagonal lattice of spacing s from height y_from up, clear of the obstacle.
// Without `sites`, only counts them (for the top of the lattice). Every row is mirror-symmetric about
// x = 0 (sites at x = j s, odd rows shifted by s/2), so the packing the flow starts from has the
// silo's symmetry; a row starting at the left wall left a gap of up to s at the right one.
void lattice_sites(const Scene& sc, double y_from, size_t count, double& top,
                   std::vector<std::pair<double, double>>* sites) {
  const double s = 1.02 * sc.grains.diameter_max, dy = s * std::sqrt(3.0) / 2, hw = 0.5 * sc.silo.width;
  size_t placed = 0;
  for (long row = 0; placed < count; ++row) {
    const double y = y_from + 0.5 * s + row * dy, shift = (row % 2) * 0.5 * s;
    const long half = (long)std::floor((hw - 0.5 * s - shift) / s + 1e-9);
    for (long j = -half - (shift > 0); j <= half && placed < count; ++j) {
      const double x = j * s + shift;
      if (std::abs(x) > hw - 0.5 * s) continue;
      if (!sc.obstacle || !touches_obstacle(*sc.obstacle, x, y, 0.5 * s)) {
        if (sites) sites->push_back({x, y});
        ++placed;
      }
    }
    top = y + 0.5 * s;
    if (row > 10000000) throw InputError(sc.source + ": grains.count: cannot place the grains");
  }
}

}  // namespace

std::vector<std::pair<double, double>> lattice_sites(const Scene& sc, double y_from, size_t count, double& top) {
  std::vector<std::pair<double, double>> sites;
  sites.reserve(count);
  lattice_sites(sc, y_from, count, top, &sites);
  return sites;
}

namespace {

// Place a grain of radius r near a lattice site of spacing s, jittered without touching neighbours or walls.
// Between the walls as the surfaces say where they are (wall_span): the side walls bound x, the
// front and rear walls z.
Vec3 place(const Scene& sc, const WallSpan& walls, std::pair<double, double> site, double r, Rng& rng) {
  const double s = 1.02 * sc.grains.diameter_max;
  const double slack = 0.9 * (0.5 * s - r);
  double x = site.first + rng.uniform(-slack, slack);
  x = std::min(std::max(x, walls.lo[0] + r), walls.hi[0] - r);
  const double front = walls.lo[2], rear = walls.hi[2];
  const double z = (rear - front) - 2 * r > 0 ? rng.uniform(front + r, rear - r) : 0.5 * (front + rear);
  return {x, site.second, z};
}

// Height of the free surface: the median over 1-d-wide columns of the highest grain top.
double free_surface(const Scene& sc, const Simulation::GrainState& g) {
  const int cols = std::max(1, (int)std::floor(sc.silo.width));
  std::vector<double> top(cols, -INFINITY);
  for (size_t i = 0; i < g.position.size(); ++i) {
    int c = (int)std::floor((g.position[i].x() + 0.5 * sc.silo.width) / sc.silo.width * cols);
    c = std::min(std::max(c, 0), cols - 1);
    top[c] = std::max(top[c], g.position[i].y() + 0.5 * g.diameter[i]);
  }
  std::sort(top.begin(), top.end());
  return top[cols / 2];
}

double highest_top(const Simulation::GrainState& g) {
  double m = -INFINITY;
  for (size_t i = 0; i < g.position.size(); ++i) m = std::max(m, g.position[i].y() + 0.5 * g.diameter[i]);
  return m;
}

std::string number_text(double v) {
  std::ostringstream m;
  m << v;
  return m.str();
}

// Whether the lowest energy of the last `window` checks is within 10 % of the lowest of the `window`
// before (it has stopped falling; a settling packing loses orders of magnitude in that time).
bool stopped_falling(const std::vector<double>& e, size_t window) {
  if (e.size() < 2 * window) return false;
  const auto end = e.end(), mid = end - (long)window, begin = mid - (long)window;
  return *std::min_element(mid, end) >= 0.9 * *std::min_element(begin, mid);
}

// What carries the kinetic energy of a fill, for the rest criterion and its messages.
struct FillRest {
  bool translation_at_rest;
  const char* key;  // the bound the translation does not meet
  std::string cause;
};
FillRest fill_rest(const Simulation& sim, const Scene& sc) {
  const double n = (double)sim.grain_count(), total = sim.kinetic_energy();
  const double trans = sim.translational_energy(), vmax = sim.max_speed();
  const int64_t id = sim.most_energetic_grain();
  const uint32_t k = sim.index_of(id);
  const Grains& g = sim.grains();
  const double m = g.mass[k], e = 0.5 * m * g.vel.get(k).squaredNorm() + 0.5 * g.omega.get(k).squaredNorm() / g.inv_inertia[k];
  std::ostringstream c;
  c.precision(3);
  c << 100 * (total > 0 ? (total - trans) / total : 0) << " % of it spin, translational energy per grain " << trans / n
    << " (fill.kinetic_energy_per_grain " << sc.fill.kinetic_energy_per_grain << "), fastest grain " << vmax
    << " (fill.max_grain_speed " << sc.fill.max_grain_speed << "); grain " << id << " at (" << g.pos.x(k) << ", "
    << g.pos.y(k) << ", " << g.pos.z(k) << ") carries " << 100 * (total > 0 ? e / total : 0) << " % of the energy";
  const bool slow = trans / n < sc.fill.kinetic_energy_per_grain;
  return {slow && vmax < sc.fill.max_grain_speed, slow ? "fill.max_grain_speed" : "fill.kinetic_energy_per_grain", c.str()};
}

void check_below_top(const Scene& sc, const Simulation::GrainState& g, const std::string& what) {
  const double h = highest_top(g), limit = sc.recirculation.top_y - sc.grains.diameter_max;
  if (h > limit) {
    std::ostringstream m;
    m << sc.source << ": recirculation.top_y: " << what << " reaches y = " << h
      << ", too close to the top of the periodic box (" << sc.recirculation.top_y
      << "); raise recirculation.top_y above " << h + sc.grains.diameter_max;
    throw InputError(m.str());
  }
}

State load_for(const Scene& scene, const std::string& path, bool allow_obstacle_change) {
  State st = read_state(path);
  const std::string diff = scene.physics_difference(st.scene, !allow_obstacle_change);
  if (!diff.empty()) throw InputError(path + ": state file from another scene (" + scene.source + "): " + diff);
  return st;
}

// Grains pass the obstacle beside it: a gap to a side wall narrower than the smallest grain lets
// none through there, and with both sides so the silo is closed (the scene parses: tests of the
// geometry's limits use such obstacles).
void refuse_closed_sides(const Scene& sc) {
  const ObstacleExtent e = obstacle_extent(*sc.obstacle);
  const double left = e.x_min + 0.5 * sc.silo.width, right = 0.5 * sc.silo.width - e.x_max;
  const double d = sc.grains.diameter_min;
  if (left >= d && right >= d) return;
  std::ostringstream m;
  m << sc.source << ": obstacle.diameter: the obstacle leaves a gap of " << std::min(left, right) << " to the "
    << (left < right ? "left" : "right") << " side wall, narrower than the smallest grain (grains.diameter_min = " << d
    << "): no grain passes there" << (std::max(left, right) < d ? " nor on the other side (a closed silo)" : "");
  throw InputError(m.str());
}

void refuse_obstacle_above(const Scene& sc, double surface, const char* what) {
  const double lowest = obstacle_extent(*sc.obstacle).y_min;
  if (lowest >= surface) {
    std::ostringstream m;
    m << sc.source << ": obstacle.h_o: the obstacle's lowest point (y = " << lowest << ") lies above " << what
      << " (y = " << surface << "): no grain would flow past it";
    throw InputError(m.str());
  }
}

}  // namespace

namespace {
// Bytes per grain and per listed pair of the solver's arrays (grains.hpp, neighbour.hpp, simulation.hpp),
// counted from the code: a simulation's grain arrays (id, 5 vectors, 4 scalars), index, rebuild
// reference, neighbour bookkeeping and the cell sort's scratch, the pair pass's sums (2 vectors), its
// copy of the centres and radii (32 B) and the cross lists' grains; a listed pair's indices, entries, shear, force and torque lever, its place in a
// cross list, and at a rebuild the carried histories (PairHistory, the index, pending).
constexpr double simulation_bytes_per_grain = 160 + 4 + 24 + 40 + 48 + 32 + 8;
constexpr double history_bytes_per_surface = 24;
constexpr double bytes_per_listed_pair = 8 + 16 + 3 * 24 + 3 * 40 + 4;
// Pairs within R_i + R_j + skin per grain: settled fills list 2.2 (150 grains, seed 7) to 2.6; twice
// the first leaves room for a denser packing.
constexpr double listed_pairs_per_grain = 4;
// A state in the file: grain datasets (id, diameter, 6 vectors), per-surface histories; the HDF5 image
// is built in memory (core driver, grown in 1 MiB steps) and copied out once to be written.
constexpr double state_file_bytes_per_grain = 16 + 6 * 24;
constexpr double file_copies = 3;  // the core driver's buffer, its growth, the image handed to the writer
// The program, its libraries, HDF5's and OpenMP's own: the resident size of a fill of one grain
// (16.3 MiB measured with /usr/bin/time -v), rounded up.
constexpr double base_bytes = 17.0 * 1024 * 1024;

double grid_cells(const Scene& sc, double top) {
  const double cutoff = sc.grains.diameter_max + sc.integration.skin;
  return std::ceil(sc.silo.width / cutoff) * std::ceil((top - sc.recirculation.exit_y) / cutoff);
}

double simulation_bytes(const Scene& sc, double grains, double top) {
  double surfaces = 0;
  for (const SurfaceSpec& sp : sc.surfaces) surfaces += frictional(sp.law) ? 1 : 0;
  return grains * (simulation_bytes_per_grain + surfaces * history_bytes_per_surface +
                   listed_pairs_per_grain * bytes_per_listed_pair) +
         12 * grid_cells(sc, top);  // cell starts and counts, the bumps' cells
}

double state_bytes(const Scene& sc, double grains) {
  return file_copies * grains * (state_file_bytes_per_grain + 5 * 24 + listed_pairs_per_grain * 40) + sc.text.size();
}
}  // namespace

MemoryEstimate memory_estimate(const Scene& sc) {
  const double n = (double)sc.grains.count;
  // The fill's box is taller than the flow's where the loose lattice stands above top_y: the lattice of
  // n grains in rows of width / (1.02 d_max) sites, rows 1.02 d_max sqrt(3)/2 apart.
  const double s = 1.02 * sc.grains.diameter_max;
  const double lattice_top = std::ceil(n / std::max(1.0, std::floor(sc.silo.width / s))) * s * std::sqrt(3.0) / 2 + s;
  const double fill_top = std::max(sc.recirculation.top_y, lattice_top);
  // The fill: its simulation, the flow's (rebuilt to write the state), the grains copied out twice, the state.
  const double grain_state = 6 * 24 + 8;
  MemoryEstimate e;
  e.fill = base_bytes + simulation_bytes(sc, n, fill_top) + simulation_bytes(sc, n, sc.recirculation.top_y) +
           2 * n * grain_state + state_bytes(sc, n);
  // A sample set: the state read (and its copy in the simulation), the frames' rows (each grain in the exit
  // region, at most random close packing of it, per frame: a row, then the H5MD arrays and their file
  // image), the full snapshots, and the state written.
  const auto& sp = sc.sample;
  const double region = (sc.silo.aperture + 2 * sp.exit_margin) * 2 * sp.exit_half_height * sc.silo.thickness;
  const double per_frame = std::min(n, std::ceil(Scene::random_close_packing * region / sc.mean_grain_volume()));
  const double frames = (double)sp.frames;
  const double snapshots = sp.snapshot_every > 0 ? std::floor(frames / (double)sp.snapshot_every) : 0;
  const double frame_rows = frames * per_frame * (64 + (1 + file_copies) * 64) + frames * 8 * 8 * (1 + file_copies);
  const double snapshot_rows = snapshots * n * 48 * (1 + file_copies);
  e.sample = base_bytes + simulation_bytes(sc, n, sc.recirculation.top_y) + n * grain_state + 2 * state_bytes(sc, n) +
             frame_rows + snapshot_rows;
  e.sample_key = snapshot_rows > frame_rows ? "sample.snapshot_every" : "sample.frames";
  return e;
}

std::string format_bytes(double b) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int u = 0;
  while (b >= 1024 && u < 6) b /= 1024, ++u;
  std::ostringstream m;
  m.precision(b < 10 ? 2 : 3);
  m << b << " " << units[u];
  return m.str();
}

double available_memory(std::string* where) {
  double best = INFINITY;
  std::string from;
  {
    std::ifstream in("/proc/meminfo");
    std::string key;
    double kib;
    std::string unit;
    while (in >> key >> kib) {
      std::getline(in, unit);
      if (key == "MemAvailable:") best = kib * 1024, from = "MemAvailable in /proc/meminfo";
    }
  }
  if (!std::isfinite(best)) {
    const long pages = sysconf(_SC_AVPHYS_PAGES), size = sysconf(_SC_PAGESIZE);
    if (pages > 0 && size > 0) best = double(pages) * double(size), from = "free physical pages (sysconf)";
  }
  // A cgroup v2 limit (a batch job's, a container's) leaves its limit less its usage.
  std::ifstream max("/sys/fs/cgroup/memory.max"), current("/sys/fs/cgroup/memory.current");
  double limit = 0, used = 0;
  if (max >> limit && current >> used && limit - used < best) best = limit - used, from = "the cgroup's memory.max less memory.current";
  if (where) *where = from;
  return best;
}

void check_memory(const Scene& sc, const std::string& stage, const std::string& key, double bytes) {
  std::string where;
  const double have = available_memory(&where);
  if (bytes > have)
    throw InputError(sc.source + ": " + key + ": the " + stage + " needs about " + format_bytes(bytes) +
                     " of memory (docs/reliability.md, \"Memory\"), this machine has " + format_bytes(have) +
                     " available (" + where + "); lower " + key + " or run it where there is more memory");
}

void check_feasible(const Scene& sc) {
  sc.check_time_step();
  if (!(sc.gravity > 0))
    throw InputError(sc.source + ": gravity: the fill settles the grains under gravity and the flow is driven by it; "
                     "gravity = 0 never comes to rest (expected a positive number)");
  if (sc.obstacle) {
    // The settled fill is lower than the loose lattice it starts from.
    double lattice_top = 0;
    lattice_sites(sc, 0.0, (size_t)sc.grains.count, lattice_top, nullptr);
    refuse_obstacle_above(sc, lattice_top, "the top of the fill's loose lattice");
    refuse_closed_sides(sc);
  }
  check_memory(sc, "fill", "grains.count", memory_estimate(sc).fill);
}

FillReport run_fill(const Scene& sc, const std::string& out) {
  const auto t0 = std::chrono::steady_clock::now();
  check_feasible(sc);
  h5::AtomicFile out_file(out);  // checks the output before the work
  Rng rng(sc.grains.seed);
  const size_t n = (size_t)sc.grains.count;
  Simulation::GrainState g;
  for (size_t i = 0; i < n; ++i) g.diameter.push_back(rng.uniform(sc.grains.diameter_min, sc.grains.diameter_max));
  double lattice_top = 0;
  const auto sites = lattice_sites(sc, 0.0, n, lattice_top);
  const WallSpan span = wall_span(silo_surfaces(sc));
  for (size_t i = 0; i < n; ++i) {
    g.position.push_back(place(sc, span, sites[i], 0.5 * g.diameter[i], rng));
    g.velocity.push_back(Vec3::Zero());
    g.omega.push_back(Vec3::Zero());
  }
  // The loose lattice may stand taller than the flow's periodic box; the outlet is closed, so the
  // fill runs in a box tall enough to hold it.
  const double top = std::max(sc.recirculation.top_y, lattice_top + sc.grains.diameter_max);
  // The pour settles on a still base (a vibrating one starts with the equilibration).
  Scene still = sc;
  for (SurfaceSpec& sp : still.surfaces) sp.motion = {};
  Simulation sim(still, top);
  log("[fill] " + std::to_string(n) + " grains on a lattice up to y = " + std::to_string(lattice_top) +
      "; effects: " + sim.effects().describe());
  sim.set_outlet_open(false);
  sim.set_grains(g);
  log("[fill] " + sim.threading());

  const double dt = sc.integration.dt, threshold = sc.fill.kinetic_energy_per_grain;
  const long chunk = steps_for(0.05, dt), max_steps = steps_for(sc.fill.max_time, dt);
  const size_t window = (size_t)std::max(1L, std::lround(FillSpec::plateau_time / (chunk * dt)));
  Progress progress("fill", max_steps, sc.progress_seconds, true);
  double peak = 0;
  size_t peak_at = 0;
  int quiet = 0;
  long done = 0;
  std::vector<double> energies;  // per grain, at every check
  std::string why;
  while (true) {
    sim.step(chunk);
    done += chunk;
    const double e = sim.kinetic_energy() / n;
    if (e > peak) peak = e, peak_at = energies.size();
    energies.push_back(e);
    // At rest: the packing has moved (its kinetic energy rose well above the threshold) and then
    // stayed below the threshold for two checks in a row.
    quiet = (peak > 10 * threshold && e < threshold) ? quiet + 1 : 0;
    progress.update(done, sim);
    if (quiet >= 2) {
      why = "kinetic energy per grain " + number_text(e) + " < fill.kinetic_energy_per_grain";
      break;
    }
    // A packing whose energy has stopped falling: at rest if the energy left is spin (Eqs. 1-2 put no
    // torque on a spin about a contact normal, which keeps it), refused early with its cause if not.
    if (peak > 10 * threshold && stopped_falling(energies, window)) {
      const FillRest rest = fill_rest(sim, sc);
      if (rest.translation_at_rest) {
        why = "its energy stopped falling at " + number_text(e) + " per grain, " + rest.cause;
        break;
      }
      if (energies.size() > peak_at + 4 * window && stopped_falling(energies, 2 * window)) {
        std::ostringstream m;
        m << sc.source << ": " << rest.key << ": the packing's kinetic energy has stopped falling at " << e
          << " per grain (> " << threshold << ") for " << 2 * FillSpec::plateau_time << " time units by t = " << sim.time()
          << ", and its translation is not at rest: " << rest.cause << "; the fill would run to fill.max_time";
        throw RunError(m.str());
      }
    }
    if (done >= max_steps) {
      std::ostringstream m;
      m << sc.source << ": fill.max_time: the packing is not at rest after " << sim.time()
        << " time units (kinetic energy per grain " << e << " > fill.kinetic_energy_per_grain = " << threshold << ")";
      throw RunError(m.str());
    }
  }
  log("[fill] at rest by t = " + number_text(sim.time()) + ": " + why);
  progress.update(done, sim, true);
  FillReport r;
  const auto state = sim.grains_by_id();
  check_below_top(sc, state, "the settled fill");
  r.fill_height = free_surface(sc, state);
  r.max_height = highest_top(state);
  r.max_overlap = sim.max_overlap();
  r.simulated_time = sim.time();
  r.grains = (long)n;
  r.steps = sim.step_count();
  // The state belongs to the flow's box: rebuild the simulation there before writing it.
  Simulation flow(sc);
  flow.set_outlet_open(false);
  flow.set_grains(state, sim.pair_histories(), sim.surface_histories());
  flow.set_step_count(sim.step_count());
  write_state(out_file, flow, "fill", rng);
  out_file.commit();
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::ostringstream m;
  m << "[fill] at rest: " << n << " grains, fill height " << r.fill_height << " (free surface, median of columns), "
    << "highest grain top " << r.max_height << ", max overlap " << r.max_overlap << ", " << r.simulated_time
    << " time units, " << format_duration(r.wall_seconds) << " wall; threads: " << sim.thread_use();
  log(m.str());
  return r;
}

void run_equilibrate(const Scene& sc, const std::string& state_in, const std::string& out) {
  State st = load_for(sc, state_in, true);
  h5::AtomicFile out_file(out);
  const bool carve = !sc.physics_difference(st.scene, true).empty();
  const size_t n = st.grains.position.size();
  Simulation::GrainState g = st.grains;
  std::vector<PairHistory> pairs = st.pairs;
  auto walls = st.surface_shear;
  g.force.clear();  // the outlet opens (and maybe an obstacle appears): forces are computed afresh
  g.torque.clear();
  if (carve) {
    // Grains inside the new obstacle move, at rest, onto free sites above the free surface, so the
    // grain count is kept; their histories (and any with the old obstacle's bumps) are dropped.
    std::vector<size_t> moved;
    std::vector<bool> is_moved(n, false);
    for (size_t i = 0; i < n; ++i)
      if (sc.obstacle && touches_obstacle(*sc.obstacle, g.position[i].x(), g.position[i].y(), 0.5 * g.diameter[i]))
        moved.push_back(i), is_moved[i] = true;
    if (sc.obstacle) refuse_obstacle_above(sc, free_surface(sc, g), "the fill's free surface");
    double top = -INFINITY;
    for (size_t i = 0; i < n; ++i)
      if (!is_moved[i]) top = std::max(top, g.position[i].y() + 0.5 * g.diameter[i]);
    double lattice_top = 0;
    const auto sites = lattice_sites(sc, top, moved.size(), lattice_top);
    const WallSpan span = wall_span(silo_surfaces(sc));
    for (size_t k = 0; k < moved.size(); ++k) {
      const size_t i = moved[k];
      g.position[i] = place(sc, span, sites[k], 0.5 * g.diameter[i], st.rng);
      g.velocity[i].setZero();
      g.omega[i].setZero();
      for (auto& [name, w] : walls)
        if (!w.empty()) w[i].setZero();
    }
    pairs.erase(std::remove_if(pairs.begin(), pairs.end(),
                               [&](const PairHistory& p) {
                                 return p.hi >= (int64_t)n || is_moved[p.lo] || is_moved[p.hi];
                               }),
                pairs.end());
    check_below_top(sc, g, "the fill with the grains moved out of the obstacle");
    log("[equilibrate] obstacle carved in: " + std::to_string(moved.size()) + " grains moved above the free surface");
  }
  Simulation sim(sc);
  sim.set_outlet_open(true);
  sim.set_grains(g, pairs, walls);
  sim.set_step_count(st.step);
  sim.set_outflow(st.outflow_fixed, st.outflow_count);
  log("[equilibrate] " + std::to_string(n) + " grains; effects: " + sim.effects().describe() + "; " + sim.threading());

  const auto& eq = sc.equilibrate;
  const double dt = sc.integration.dt;
  // The outflow counter every 0.05 time units from the opening: the transient the pipeline
  // discards, seen (its steadiness figure; docs/output-format.md, "equilibration/").
  std::vector<int64_t> series_step{(int64_t)sim.step_count()};
  std::vector<double> series_time{sim.time()}, series_mass{sim.outflow_mass()};
  auto record = [&] {
    series_step.push_back((int64_t)sim.step_count());
    series_time.push_back(sim.time());
    series_mass.push_back(sim.outflow_mass());
  };
  if (eq.criterion == SteadyCriterion::fixed_time) {
    const long total = steps_for(eq.time, dt), chunk = std::min(total, steps_for(0.05, dt));
    Progress progress("equilibrate", total, sc.progress_seconds);
    for (long done = 0; done < total;) {
      const long k = std::min(chunk, total - done);
      sim.step(k);
      done += k;
      record();
      progress.update(done, sim, done == total);
    }
  } else {
    const long window = steps_for(eq.window, dt), max_steps = steps_for(eq.max_time, dt);
    const long min_steps = steps_for(eq.time, dt);
    Progress progress("equilibrate", max_steps, sc.progress_seconds, true);
    std::vector<double> rates;
    long done = 0;
    while (true) {
      const double m0 = sim.outflow_mass();
      for (long k = 0; k < window;) {
        const long c = std::min(window - k, steps_for(0.05, dt));
        sim.step(c);
        k += c;
        done += c;
        record();
        progress.update(done, sim);
      }
      rates.push_back((sim.outflow_mass() - m0) / (window * dt));
      if (done >= min_steps && (int)rates.size() >= eq.windows) {
        auto first = rates.end() - eq.windows;
        const double lo = *std::min_element(first, rates.end()), hi = *std::max_element(first, rates.end());
        double mean = 0;
        for (auto it = first; it != rates.end(); ++it) mean += *it / eq.windows;
        std::ostringstream m;
        m << "[equilibrate] t = " << sim.time() << ": last " << eq.windows << " window flow rates from " << lo
          << " to " << hi << " (spread " << (mean > 0 ? (hi - lo) / mean : INFINITY) << ", tolerance "
          << eq.tolerance << ")";
        log(m.str());
        if (mean > 0 && (hi - lo) <= eq.tolerance * mean) break;
      }
      if (done >= max_steps) {
        std::ostringstream m;
        m << sc.source << ": equilibrate.max_time: the flow rate is not steady after " << eq.max_time
          << " time units (last window rates:";
        for (size_t k = rates.size() > 5 ? rates.size() - 5 : 0; k < rates.size(); ++k) m << " " << rates[k];
        m << ")";
        throw RunError(m.str());
      }
    }
    progress.update(done, sim, true);
  }
  log("[equilibrate] threads: " + sim.thread_use());
  write_state(out_file, sim, "equilibrate", st.rng);
  const hsize_t rows = series_step.size();
  h5::write(out_file, "equilibration/step", series_step, {rows});
  h5::write(out_file, "equilibration/time", series_time, {rows});
  h5::write(out_file, "equilibration/outflow_mass", series_mass, {rows});
  out_file.commit();
}

namespace {
void check_steps_fit(long step, long more, const std::string& what) {
  long end;
  if (__builtin_add_overflow(step, more, &end))
    throw InputError(what + ": " + std::to_string(more) + " more steps after step " + std::to_string(step) +
                     " overflow the 64-bit step counter");
}

// Where the time of `steps` steps went, per part of the step (and the frames' output, if >= 0).
void log_timings(const char* stage, const Simulation& sim, long steps, double output_seconds) {
  const double per = 1e9 / (double(steps) * sim.grain_count());
  std::ostringstream m;
  m << "[" << stage << "] where the time goes (" << steps << " steps, " << sim.neighbour_rebuilds() << " neighbour builds, "
    << double(sim.neighbour_pairs()) / sim.grain_count() << " listed pairs and "
    << double(sim.contact_count()) / sim.grain_count() << " contacts per grain):";
  for (const auto& t : sim.timings()) m << "\n  " << t.part << ": " << per * t.seconds << " ns per particle-step";
  m << "\n  threads: " << sim.thread_use();
  if (output_seconds >= 0) m << "\n  output (frames): " << per * output_seconds << " ns per particle-step";
  log(m.str());
}
}  // namespace

void run_sample(const Scene& sc, const std::string& state_in, const std::string& out, const std::string& frames_out) {
  const MemoryEstimate need = memory_estimate(sc);
  check_memory(sc, "sample set", need.sample_key, need.sample);
  State st = load_for(sc, state_in, false);
  if (st.stage == "fill") throw InputError(state_in + ": a fill state (outlet closed): run equilibrate first");
  Simulation sim = resume(sc, st, state_in);
  h5::AtomicFile frames_file(frames_out), state_file(out);  // both checked before the run
  log("[sample] " + std::to_string(sim.grain_count()) + " grains; " + sim.threading());
  const auto& sp = sc.sample;
  SampleWriter writer(sim, sp.snapshot_every);
  const long total = sp.frames * sp.frame_interval;  // fits: Scene::check_step_counts
  check_steps_fit(st.step, total, "sample.frames");
  Progress progress("sample", total, sc.progress_seconds);
  double output_seconds = 0;
  for (long f = 0; f < sp.frames; ++f) {
    sim.keep_pair_forces(writer.snapshot_next());
    sim.step(sp.frame_interval);
    const auto t0 = std::chrono::steady_clock::now();
    writer.record(sim);
    output_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    progress.update((f + 1) * sp.frame_interval, sim, f + 1 == sp.frames);
  }
  const auto t0 = std::chrono::steady_clock::now();
  writer.write(frames_file, sim);
  output_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  log_timings("sample", sim, total, output_seconds);
  write_state(state_file, sim, "sample", st.rng);
  h5::commit_together({&frames_file, &state_file});  // a set's frames and its state land together
}

double run_steps(const Scene& sc, const std::string& state_in, const std::string& out, long steps) {
  State st = load_for(sc, state_in, false);
  check_steps_fit(st.step, steps, "--steps");
  Simulation sim = resume(sc, st, state_in);
  std::optional<h5::AtomicFile> out_file;
  if (!out.empty()) out_file.emplace(out);
  log("[run] " + std::to_string(sim.grain_count()) + " grains; " + sim.threading());
  Progress progress("run", steps, sc.progress_seconds);
  const auto t0 = std::chrono::steady_clock::now();
  const long chunk = std::max(1L, std::min(steps, 1000L));
  for (long done = 0; done < steps;) {
    const long k = std::min(chunk, steps - done);
    sim.step(k);
    done += k;
    progress.update(done, sim);
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  log_timings("run", sim, steps, -1);
  if (out_file) {
    write_state(*out_file, sim, st.stage, st.rng);
    out_file->commit();
  }
  return secs;
}

std::string state_info_json(const std::string& path) {
  State st = read_state(path);
  Simulation sim(st.scene);
  sim.set_outlet_open(st.outlet_open);
  Simulation::GrainState g = st.grains;
  g.force.clear();
  g.torque.clear();
  sim.set_grains(g, st.pairs, st.surface_shear);  // computes forces, hence contacts and overlaps
  // nlohmann::json writes a non-finite number (the fill height of a sparse state) as null.
  const nlohmann::ordered_json j = {
      {"grains", g.position.size()},
      {"stage", st.stage},
      {"step", st.step},
      {"time", st.step * st.scene.integration.dt},
      {"outlet_open", st.outlet_open},
      {"fill_height", free_surface(st.scene, g)},
      {"highest_grain_top", highest_top(g)},
      {"max_overlap", sim.max_overlap()},
      {"contacts", sim.contact_count()},
      {"kinetic_energy", sim.kinetic_energy()},
      {"outflow_mass", st.outflow_fixed * Simulation::mass_quantum},
      {"outflow_count", st.outflow_count},
      {"scene", st.scene.name},
  };
  return j.dump();
}

}  // namespace silo
