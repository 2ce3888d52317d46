#include "scene/format1.hpp"

#include <map>
#include <string>

namespace silo {

std::vector<SurfaceSpec> format1_surfaces(Section& w, const LawSpec& contact) {
  const std::map<std::string, double> mu = {{"front", w.non_negative("front")}, {"rear", w.non_negative("rear")},
                                            {"left", w.non_negative("side")},   {"right", w.non_negative("side")},
                                            {"base", w.non_negative("base")}};
  w.finish();
  std::vector<SurfaceSpec> out;
  for (const char* name : surface_names) {
    SurfaceSpec sp{name, contact, {}};
    sp.law.set("mu", mu.at(name));
    out.push_back(sp);
  }
  return out;
}

}  // namespace silo
