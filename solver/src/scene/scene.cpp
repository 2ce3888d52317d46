#include "scene/scene.hpp"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <vector>
#include <sstream>

#include "geometry/obstacle.hpp"
#include "scene/format1.hpp"
#include "scene/yaml_section.hpp"

namespace silo {

namespace {

// A law's parameters (its table: contact_law.hpp) from a section. With `grains`, a surface's own: mu
// is required, every other key optional and defaulting to the grains' value.
LawSpec parse_law(Section& sec, const std::string& name, const LawSpec* grains) {
  LawSpec spec;
  if (grains) spec = *grains;
  spec.law = name;
  with_law_type(name, [&](auto tag) {
    for (const auto& p : decltype(tag)::type::parameters) {
      const std::string key = p.key;
      if (grains && key != "mu" && !sec.has(key)) continue;
      spec.set(key, p.positive ? sec.positive(key) : sec.non_negative(key));
    }
  });
  return spec;
}

// yaml-cpp keeps the first of two equal keys and says nothing; a scene with `width: 20` and
// `width: 30` must be refused. Walks the parser's events and remembers each mapping's keys.
class DuplicateKeys : public YAML::EventHandler {
 public:
  explicit DuplicateKeys(const std::string& source) : source_(source) {}
  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& m, YAML::anchor_t) override { scalar("~", m); }
  void OnAlias(const YAML::Mark& m, YAML::anchor_t) override { scalar("*alias", m); }
  void OnScalar(const YAML::Mark& m, const std::string&, YAML::anchor_t, const std::string& v) override { scalar(v, m); }
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    open(false);
  }
  void OnSequenceEnd() override { close(); }
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    open(true);
  }
  void OnMapEnd() override { close(); }

 private:
  struct Frame {
    bool map, want_key = true;
    std::string path, last_key;
    std::map<std::string, int> line_of;
  };
  void scalar(const std::string& v, const YAML::Mark& m) {
    if (frames_.empty() || !frames_.back().map) return;
    Frame& f = frames_.back();
    if (f.want_key) {
      const std::string key = f.path.empty() ? v : f.path + "." + v;
      auto [it, fresh] = f.line_of.emplace(v, m.line + 1);
      if (!fresh)
        throw InputError(source_ + ": " + key + ": key given twice (lines " + std::to_string(it->second) + " and " +
                         std::to_string(m.line + 1) + ")");
      f.last_key = v;
    }
    f.want_key = !f.want_key;
  }
  void open(bool map) {
    std::string path;
    if (!frames_.empty() && frames_.back().map) {
      Frame& parent = frames_.back();
      path = parent.path.empty() ? parent.last_key : parent.path + "." + parent.last_key;
      parent.want_key = true;  // this collection is the value of the parent's last key
    }
    frames_.push_back({map, true, path, "", {}});
  }
  void close() { frames_.pop_back(); }
  const std::string& source_;
  std::vector<Frame> frames_;
};

// name: the scene's name, plain text.
void parse_name(Section& top, Scene& s) {
  const YAML::Node name = top.raw("name");
  if (!name.IsScalar()) top.fail("name", std::string("expected a plain text name, got ") + (name.IsNull() ? "nothing" : "a list or a mapping"));
  s.name = name.as<std::string>();
}

// grains: count, diameters (uniform in [min, max]), density, seed.
void parse_grains(Section& top, Scene& s) {
  Section g = top.sub("grains");
  s.grains.count = g.integer("count", 1);
  s.grains.diameter_min = g.positive("diameter_min");
  s.grains.diameter_max = g.positive("diameter_max");
  if (s.grains.diameter_max < s.grains.diameter_min)
    g.fail(g.key("diameter_max"), "must be >= diameter_min");
  s.grains.density = g.positive("density");
  s.grains.seed = (unsigned long long)g.integer("seed", 0);
  g.finish();
}

// silo: width, thickness and aperture (the paper's W, t and D).
void parse_silo(Section& top, Scene& s) {
  Section w = top.sub("silo");
  s.silo.width = w.positive("width");
  s.silo.thickness = w.positive("thickness");
  s.silo.aperture = w.positive("aperture");
  if (s.silo.aperture >= s.silo.width)
    w.fail(w.key("aperture"), "aperture " + Section::fmt(s.silo.aperture) + " is not narrower than the silo width " +
                                  Section::fmt(s.silo.width));
  if (s.silo.thickness < s.grains.diameter_max)
    w.fail(w.key("thickness"), "thinner than the largest grain (" + Section::fmt(s.grains.diameter_max) + ")");
  if (s.silo.width < 2 * s.grains.diameter_max) w.fail(w.key("width"), "narrower than two largest grains");
  w.finish();
}

// recirculation: the periodic box from exit_y below the outlet to top_y.
void parse_recirculation(Section& top, Scene& s) {
  Section r = top.sub("recirculation");
  s.recirculation.exit_y = r.number("exit_y");
  s.recirculation.top_y = r.number("top_y");
  if (s.recirculation.exit_y >= -s.grains.diameter_max)
    r.fail(r.key("exit_y"), "must lie below the outlet by more than a grain diameter, got " +
                                Section::fmt(s.recirculation.exit_y));
  if (s.recirculation.top_y <= 2 * s.grains.diameter_max)
    r.fail(r.key("top_y"), "must lie above the base, got " + Section::fmt(s.recirculation.top_y));
  r.finish();
}

// contact: the grains' law, parsed first: the surfaces and the obstacle default to it.
void parse_contact(Section& top, Scene& s) {
  // The grains' law first: the surfaces and the obstacle default to it.
  Section c = top.sub("contact");
  const std::string law = c.has("law") ? c.raw("law").as<std::string>("") : SpringDashpot::name;
  if (!with_law_type(law, [](auto) {}))
    c.fail(c.key("law"), "expected one of " + law_names() + ", got '" + law + "'");
  s.contact = parse_law(c, law, nullptr);
  c.finish();
}

// surfaces: each of the silo's surfaces with its own law (format 2), or walls: (format 1).
void parse_surfaces(Section& top, Scene& s) {
  if (top.has("walls") && top.has("surfaces"))
    top.fail("walls", "give surfaces: (scene format 2) or walls: (format 1), not both");
  if (top.has("walls")) {
    Section w = top.sub("walls");
    s.surfaces = format1_surfaces(w, s.contact);
    return;
  }
  Section w = top.sub("surfaces");
  for (const char* name : surface_names) {
    Section one = w.sub(name);
    SurfaceSpec sp{name, parse_law(one, s.contact.law, &s.contact), {}};
    if (one.has("motion")) {
      // A vibrating base: the oscillation along its normal (docs/scene.md).
      if (sp.name != "base") one.fail(one.key("motion"), "only the base moves (an oscillation along its normal)");
      Section m = one.sub("motion");
      sp.motion.amplitude = m.non_negative("amplitude");
      sp.motion.frequency = m.positive("frequency");
      m.finish();
    }
    s.surfaces.push_back(sp);
    one.finish();
  }
  w.finish();
}

// obstacle: its shape, size, height h_o and bumps, checked against the silo; none or absent: no obstacle.
void parse_obstacle(Section& top, Scene& s) {
  if (!top.has("obstacle") || (top.raw("obstacle").IsScalar() && top.raw("obstacle").as<std::string>() == "none"))
    return;
  Section o = top.sub("obstacle");
  ObstacleSpec ob;
  if (o.has("shape")) {  // format 1 files have none: the paper's circle
    const auto& names = obstacle_shape_names();
    const std::string name = o.word("shape", std::set<std::string>(names.begin(), names.end()));
    ob.shape = (ObstacleShape)(std::find(names.begin(), names.end(), name) - names.begin());
  }
  ob.diameter = o.positive("diameter");
  if (shape_has_height(ob.shape))
    ob.height = o.positive("height");
  else if (o.has("height"))
    o.fail(o.key("height"), "only a bar has a height (shape: " + shape_name(ob.shape) + ")");
  ob.h_o = o.number("h_o");
  ob.reference = o.word("h_o_reference", {"lowest_point", "centre"}) == "centre" ? HoReference::centre
                                                                                 : HoReference::lowest_point;
  if (o.has("rotation")) ob.rotation = o.number("rotation");
  ob.bump_diameter = o.positive("bump_diameter");
  ob.law = parse_law(o, s.contact.law, &s.contact);
  o.finish();
  if (auto p = obstacle_size_problem(ob)) o.fail(o.key(p->key), p->what);
  // The bumps' envelope as laid (obstacle.cpp), after rotation.
  const ObstacleExtent e = obstacle_extent(ob);
  if (e.y_min < 0) o.fail(o.key("h_o"), "the obstacle cuts the base (lowest point at y = " + Section::fmt(e.y_min) + ")");
  if (std::max(-e.x_min, e.x_max) > 0.5 * s.silo.width)
    o.fail(o.key("diameter"), "the obstacle cuts the side walls" +
                                  (ob.rotation != 0 ? " (at obstacle.rotation = " + Section::fmt(ob.rotation) + ")" : std::string()));
  if (e.y_max > s.recirculation.top_y) o.fail(o.key("h_o"), "the obstacle reaches above recirculation.top_y");
  if (ob.bump_diameter > s.silo.thickness) o.fail(o.key("bump_diameter"), "thicker than the silo");
  s.obstacle = ob;
}

// integration: dt and its checks, the neighbour lists' skin.
void parse_integration(Section& top, Scene& s) {
  Section i = top.sub("integration");
  s.integration.dt = i.positive("dt");
  s.integration.min_steps_per_collision = i.positive("min_steps_per_collision");
  s.integration.skin = i.positive("skin");
  s.integration.max_overlap = i.positive("max_overlap");
  i.finish();
}

// fill: when the poured grains are at rest.
void parse_fill(Section& top, Scene& s) {
  Section f = top.sub("fill");
  s.fill.kinetic_energy_per_grain = f.positive("kinetic_energy_per_grain");
  s.fill.max_time = f.positive("max_time");
  if (f.has("max_grain_speed")) s.fill.max_grain_speed = f.positive("max_grain_speed");
  f.finish();
}

// equilibrate: the steady-flow criterion.
void parse_equilibrate(Section& top, Scene& s) {
  Section e = top.sub("equilibrate");
  s.equilibrate.criterion = e.word("criterion", {"steady_flow", "fixed_time"}) == "fixed_time"
                                ? SteadyCriterion::fixed_time
                                : SteadyCriterion::steady_flow;
  s.equilibrate.time = e.non_negative("time");
  s.equilibrate.window = e.positive("window");
  s.equilibrate.windows = (int)e.integer("windows", 2);
  s.equilibrate.tolerance = e.positive("tolerance");
  s.equilibrate.max_time = e.positive("max_time");
  if (s.equilibrate.max_time < s.equilibrate.time) e.fail(e.key("max_time"), "shorter than equilibrate.time");
  e.finish();
}

// sample: frames, their interval, snapshots, the exit region.
void parse_sample(Section& top, Scene& s) {
  Section p = top.sub("sample");
  s.sample.frames = p.integer("frames", 1);
  s.sample.frame_interval = p.integer("frame_interval", 1);
  s.sample.snapshot_every = p.integer("snapshot_every", 0);
  Section r = p.sub("exit_region");
  s.sample.exit_margin = r.non_negative("margin");
  s.sample.exit_half_height = r.positive("half_height");
  r.finish();
  p.finish();
}

// output: how often progress is printed.
void parse_output(Section& top, Scene& s) {
  Section o = top.sub("output");
  s.progress_seconds = o.positive("progress_seconds");
  o.finish();
}
}  // namespace

double grain_mass(double diameter, double density) { return density * M_PI * diameter * diameter * diameter / 6.0; }

Scene Scene::from_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open scene file");
  std::stringstream buf;
  buf << in.rdbuf();
  return from_yaml(buf.str(), path);
}

Scene Scene::from_yaml(const std::string& yaml_text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw InputError(source + ": not valid YAML: " + e.what());
  }
  {
    std::istringstream in(yaml_text);
    YAML::Parser parser(in);
    DuplicateKeys finder(source);
    while (parser.HandleNextDocument(finder)) {
    }
  }
  Scene s;
  s.text = yaml_text;
  s.source = source;
  Section top(root, "", s.source);
  // Section by section, each after those it depends on (the silo's size on the grains', the
  // surfaces' and the obstacle's laws on the contact's, the obstacle's checks on the silo).
  parse_name(top, s);
  parse_grains(top, s);
  parse_silo(top, s);
  parse_recirculation(top, s);
  parse_contact(top, s);
  parse_surfaces(top, s);
  parse_obstacle(top, s);
  s.gravity = top.non_negative("gravity");
  parse_integration(top, s);
  parse_fill(top, s);
  parse_equilibrate(top, s);
  parse_sample(top, s);
  s.check_step_counts();
  parse_output(top, s);
  top.finish();
  s.check_capacity();
  return s;
}

void Scene::check_step_counts() const {
  long steps;
  if (__builtin_mul_overflow(sample.frames, sample.frame_interval, &steps))
    throw InputError(source + ": sample.frames: " + std::to_string(sample.frames) + " frames of " +
                     std::to_string(sample.frame_interval) + " steps do not fit in a 64-bit step counter");
  // The stages' durations in steps (stages.cpp: lround(time / dt)) must fit it too, with room to add.
  const std::pair<const char*, double> durations[] = {{"fill.max_time", fill.max_time},
                                                      {"equilibrate.time", equilibrate.time},
                                                      {"equilibrate.window", equilibrate.window},
                                                      {"equilibrate.max_time", equilibrate.max_time}};
  for (const auto& [key, time] : durations)
    if (!(time / integration.dt <= 0x1p62)) {
      std::ostringstream m;
      m << source << ": " << key << ": " << time << " time units are " << time / integration.dt
        << " steps of dt = " << integration.dt << ", more than the 64-bit step counter holds";
      throw InputError(m.str());
    }
}

double Scene::mean_grain_volume() const {
  // Diameters uniform in [d_min, d_max]: <d^3> = (d_max^4 - d_min^4) / (4 (d_max - d_min)).
  const double a = grains.diameter_min, b = grains.diameter_max;
  const double d3 = b > a ? (b * b * b * b - a * a * a * a) / (4 * (b - a)) : a * a * a;
  return M_PI / 6.0 * d3;
}

void Scene::check_capacity() const {
  // The settled fill must stay below the top of the periodic box by a grain (stages.cpp). Poured
  // grains settle at or below random close packing, so more grains than that packing holds there can
  // never fit: refused here, before anything is allocated.
  const double height = recirculation.top_y - grains.diameter_max;
  double area = silo.width * height;
  if (obstacle) area -= obstacle_area(*obstacle);
  const double capacity = random_close_packing * area * silo.thickness / mean_grain_volume();
  if ((double)grains.count > capacity) {
    std::ostringstream m;
    m << source << ": grains.count: " << grains.count << " grains cannot settle in this silo: below recirculation.top_y = "
      << recirculation.top_y << " (less a grain) it holds at most " << (long)capacity
      << " at random close packing (" << random_close_packing << "); lower grains.count or raise recirculation.top_y to "
      << "at least "
      << grains.diameter_max + ((double)grains.count * mean_grain_volume() / (random_close_packing * silo.thickness) +
                                (area < silo.width * height ? silo.width * height - area : 0.0)) / silo.width;
    throw InputError(m.str());
  }
}

const SurfaceSpec& Scene::surface(const std::string& name) const {
  for (const auto& sp : surfaces)
    if (sp.name == name) return sp;
  throw InputError(source + ": surfaces." + name + ": no such surface");
}

std::vector<Scene::Interaction> Scene::interactions(double d) const {
  const double m = grain_mass(d, grains.density), R = 0.5 * d;
  std::vector<Interaction> out{{"grain-grain", &contact, {0.5 * m, 0.5 * R}}};
  for (const auto& sp : surfaces) out.push_back({"grain-" + sp.name, &sp.law, {m, R}});
  if (obstacle) {
    const double b = 0.5 * obstacle->bump_diameter;
    out.push_back({"grain-obstacle", &obstacle->law, {m, R * b / (R + b)}});
  }
  return out;
}

Scene::Collision Scene::stiffest_collision() const {
  Collision c{"", INFINITY};
  for (const auto& i : interactions(grains.diameter_min)) {
    const double t = collision_time(*i.law, i.impact);
    if (t < c.t_c) c = {i.between, t};
  }
  return c;
}

void Scene::check_time_step() const {
  const Collision c = stiffest_collision();
  double steps = c.t_c / integration.dt;
  if (steps < integration.min_steps_per_collision) {
    std::ostringstream m;
    m << source << ": integration.dt: a time step of " << integration.dt << " resolves the stiffest collision (t_c = "
      << c.t_c << ", " << c.between << " with grains of diameter " << grains.diameter_min << ") in " << steps
      << " steps, fewer than integration.min_steps_per_collision = " << integration.min_steps_per_collision;
    throw InputError(m.str());
  }
}

std::string Scene::physics_difference(const Scene& o, bool compare_obstacle) const {
  std::ostringstream d;
  auto cmp = [&](const char* key, double a, double b) {
    if (d.tellp() == 0 && a != b) d << key << " is " << b << " in the state's scene, " << a << " here";
  };
  cmp("grains.count", (double)grains.count, (double)o.grains.count);
  cmp("grains.diameter_min", grains.diameter_min, o.grains.diameter_min);
  cmp("grains.diameter_max", grains.diameter_max, o.grains.diameter_max);
  cmp("grains.density", grains.density, o.grains.density);
  cmp("grains.seed", (double)grains.seed, (double)o.grains.seed);
  cmp("silo.width", silo.width, o.silo.width);
  cmp("silo.thickness", silo.thickness, o.silo.thickness);
  cmp("silo.aperture", silo.aperture, o.silo.aperture);
  cmp("recirculation.exit_y", recirculation.exit_y, o.recirculation.exit_y);
  cmp("recirculation.top_y", recirculation.top_y, o.recirculation.top_y);
  auto cmp_law = [&](const std::string& where, const LawSpec& a, const LawSpec& b) {
    if (d.tellp() == 0 && a.law != b.law) d << where << ".law is " << b.law << " in the state's scene, " << a.law << " here";
    for (const auto& [key, value] : a.values) cmp((where + "." + key).c_str(), value, b.get(key));
  };
  cmp_law("contact", contact, o.contact);
  for (size_t k = 0; k < surfaces.size() && k < o.surfaces.size(); ++k) {
    cmp_law("surfaces." + surfaces[k].name, surfaces[k].law, o.surfaces[k].law);
    const std::string m = "surfaces." + surfaces[k].name + ".motion.";
    cmp((m + "amplitude").c_str(), surfaces[k].motion.amplitude, o.surfaces[k].motion.amplitude);
    cmp((m + "frequency").c_str(), surfaces[k].motion.frequency, o.surfaces[k].motion.frequency);
  }
  cmp("gravity", gravity, o.gravity);
  // time = step x dt: another dt would rescale the clock of everything the state has done.
  cmp("integration.dt", integration.dt, o.integration.dt);
  if (compare_obstacle && d.tellp() == 0) {
    if (obstacle.has_value() != o.obstacle.has_value()) {
      d << "obstacle is " << (o.obstacle ? "present" : "absent") << " in the state's scene, "
        << (obstacle ? "present" : "absent") << " here";
    } else if (obstacle) {
      if (obstacle->shape != o.obstacle->shape)
        d << "obstacle.shape is " << shape_name(o.obstacle->shape) << " in the state's scene, " << shape_name(obstacle->shape)
          << " here";
      cmp("obstacle.diameter", obstacle->diameter, o.obstacle->diameter);
      cmp("obstacle.height", obstacle->height, o.obstacle->height);
      cmp("obstacle.rotation", obstacle->rotation, o.obstacle->rotation);
      cmp("obstacle centre height", obstacle->centre_y(), o.obstacle->centre_y());
      cmp("obstacle.bump_diameter", obstacle->bump_diameter, o.obstacle->bump_diameter);
      cmp_law("obstacle", obstacle->law, o.obstacle->law);
    }
  }
  return d.str();
}

}  // namespace silo
