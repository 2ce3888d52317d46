// The contact laws a scene can name (`contact.law`), and a law's parameters as the scene gives them.
// Registering a law: its file (contact_law.hpp says what a law answers; spring_dashpot.hpp is the
// paper's) and its type in RegisteredLaws. The passes are templated on the law; nothing else changes.
#pragma once

#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "law/contact_law.hpp"
#include "law/hertz_history.hpp"
#include "law/spring_dashpot.hpp"

namespace silo {

template <class Law>
struct LawTag {
  using type = Law;
};

// The registered laws, by the name a scene gives (`contact.law`).
using RegisteredLaws = std::tuple<SpringDashpot, HertzHistory>;

// Calls f(LawTag<Law>{}) for the registered law called `name`; returns false if none has that name.
template <class F>
bool with_law_type(const std::string& name, F&& f) {
  return std::apply([&](auto... law) { return ((name == decltype(law)::name ? (f(LawTag<decltype(law)>{}), true) : false) || ...); },
                    RegisteredLaws{});
}

// The registered laws' names, for error messages: "a | b".
inline std::string law_names() {
  return std::apply([](auto... law) { std::string s; ((s += (s.empty() ? "" : " | ") + std::string(decltype(law)::name)), ...); return s; },
                    RegisteredLaws{});
}

// A law by name with its parameters by key, in the law's parameter order: the scene's `contact:`,
// or a surface's own (the grains' values with the surface's overrides).
struct LawSpec {
  std::string law = SpringDashpot::name;
  std::vector<std::pair<std::string, double>> values;

  double get(const std::string& key) const {
    for (const auto& [k, v] : values)
      if (k == key) return v;
    return NAN;
  }
  void set(const std::string& key, double value) {
    for (auto& [k, v] : values)
      if (k == key) {
        v = value;
        return;
      }
    values.emplace_back(key, value);
  }
  bool operator==(const LawSpec& o) const { return law == o.law && values == o.values; }
};

// The typed law of a spec (its law must be Law).
template <class Law>
Law make_law(const LawSpec& s) {
  Law law{};
  for (const auto& p : Law::parameters) law.*(p.value) = s.get(p.key);
  return law;
}

// The law's own answers for a spec whose type is known only by name.
inline double collision_time(const LawSpec& s, const Impact& i) {
  double t = NAN;
  with_law_type(s.law, [&](auto tag) { t = make_law<typename decltype(tag)::type>(s).collision_time(i); });
  return t;
}
inline double restitution(const LawSpec& s, const Impact& i) {
  double e = NAN;
  with_law_type(s.law, [&](auto tag) { e = make_law<typename decltype(tag)::type>(s).restitution(i); });
  return e;
}
inline bool frictional(const LawSpec& s) {
  bool f = false;
  with_law_type(s.law, [&](auto tag) { f = make_law<typename decltype(tag)::type>(s).frictional(); });
  return f;
}

}  // namespace silo
