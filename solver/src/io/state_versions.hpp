// What earlier state formats laid out differently, apart from the current reader (state_io.cpp):
// version 1 kept the five walls' tangential histories under walls/, the side walls by their old
// names; versions 2 and 3 under surfaces/, by the surfaces' names.
#pragma once

#include <cstdint>
#include <string>

namespace silo {

// The group that holds the surfaces' histories in a state of `version`.
inline std::string history_group(int64_t version) { return version == 1 ? "walls" : "surfaces"; }

// The name a state of `version` stores surface `surface`'s history under.
inline std::string stored_surface_name(int64_t version, const std::string& surface) {
  if (version != 1) return surface;
  if (surface == "left") return "side_left";
  if (surface == "right") return "side_right";
  return surface;  // front, rear, base
}

}  // namespace silo
