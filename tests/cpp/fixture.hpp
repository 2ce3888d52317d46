// Scenes for tests: a complete scene text with the paper's contact law, edited key by key.
#pragma once

#include <map>
#include <regex>
#include <string>

#include "scene/scene.hpp"
#include "core/simulation.hpp"

namespace silo::test {

// A small closed-box scene (no obstacle unless added): W = 10, t = 1.2, D = 4, periodic box -7..30, in
// the current scene format (surfaces:, docs/scene.md): smooth front and rear walls, rough side walls
// and base, each with the grains' law.
inline std::string base_scene_text() {
  return R"(name: test
grains:
  count: 1
  diameter_min: 0.9
  diameter_max: 1.1
  density: 1.0
  seed: 7
silo:
  width: 10
  thickness: 1.2
  aperture: 4
recirculation:
  exit_y: -7
  top_y: 30
surfaces:
  front: {mu: 0.0}
  rear: {mu: 0.0}
  left: {mu: 0.4}
  right: {mu: 0.4}
  base: {mu: 0.4}
contact:
  k_n: 1.0e6
  gamma_n: 200
  k_t: 285714.2857142857
  gamma_t: 200
  mu: 0.4
gravity: 1.0
integration:
  dt: 1.0e-4
  min_steps_per_collision: 10
  skin: 0.2
  max_overlap: 0.05
fill:
  kinetic_energy_per_grain: 1.0e-5
  max_time: 200
equilibrate:
  criterion: fixed_time
  time: 1
  window: 1
  windows: 3
  tolerance: 0.1
  max_time: 10
sample:
  frames: 10
  frame_interval: 10
  snapshot_every: 0
  exit_region:
    margin: 1.0
    half_height: 1.0
output:
  progress_seconds: 1000
)";
}

// Replace the value of `key` (the first "  key: value" or "key: value" line) in a scene text.
// Plain string search, not std::regex: GCC 12's libstdc++ regex trips -Wmaybe-uninitialized under
// -fsanitize=address with -Werror, which would keep the sanitizer build of the tests from compiling.
inline std::string with(std::string text, const std::string& key, const std::string& value) {
  for (size_t pos = 0; pos < text.size();) {
    size_t eol = text.find('\n', pos);
    if (eol == std::string::npos) eol = text.size();
    size_t k = pos;
    while (k < eol && text[k] == ' ') ++k;
    if (text.compare(k, key.size(), key) == 0 && k + key.size() < eol && text[k + key.size()] == ':')
      return text.substr(0, k) + key + ": " + value + text.substr(eol);
    pos = eol + 1;
  }
  throw std::runtime_error("fixture: no key " + key);
}

// Replace surface `name`'s keys (the braces of its "  name: {mu: 0.4}" line), e.g. "mu: 0.4, k_n: 4.0e6".
inline std::string with_surface(const std::string& text, const std::string& name, const std::string& keys) {
  const std::string line = "\n  " + name + ": {";
  const size_t at = text.find(line, text.find("\nsurfaces:\n"));
  if (at == std::string::npos) throw std::runtime_error("fixture: no surface " + name);
  const size_t open = at + line.size(), close = text.find('}', open);
  return text.substr(0, open) + keys + text.substr(close);
}
// A surface's friction coefficient.
inline std::string with_mu(const std::string& text, const std::string& surface, const std::string& mu) {
  return with_surface(text, surface, "mu: " + mu);
}
inline bool is_surface_name(const std::string& name) {
  for (const char* s : surface_names)
    if (name == s) return true;
  return false;
}
// One edit of a scene text: a surface's name sets its mu, any other key its value.
inline std::string edited(const std::string& text, const std::string& key, const std::string& value) {
  return is_surface_name(key) ? with_mu(text, key, value) : with(text, key, value);
}

inline std::string obstacle_block(double diameter, double h_o, double mu = 0.4) {
  return "obstacle:\n  diameter: " + std::to_string(diameter) + "\n  h_o: " + std::to_string(h_o) +
         "\n  h_o_reference: lowest_point\n  bump_diameter: 0.3\n  mu: " + std::to_string(mu) + "\n";
}

inline Scene scene_from(const std::string& text) { return Scene::from_yaml(text, "test-scene"); }

// The message of the InputError that parsing `text` (as the file bad.yaml) throws (empty if none).
inline std::string parse_error(const std::string& text) {
  try {
    Scene::from_yaml(text, "bad.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// One grain per entry.
struct GrainInit {
  Vec3 x, v, w;
  double d;
};
inline Simulation::GrainState grains(const std::vector<GrainInit>& list) {
  Simulation::GrainState s;
  for (auto& g : list) {
    s.position.push_back(g.x);
    s.velocity.push_back(g.v);
    s.omega.push_back(g.w);
    s.diameter.push_back(g.d);
  }
  return s;
}

}  // namespace silo::test
