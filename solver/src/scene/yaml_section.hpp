// A YAML mapping read strictly, for the scene's parsers (scene.cpp, format1.cpp): every key read is
// remembered, a leftover is an error, and each error names the file and the key path.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <sstream>
#include <string>

#include "base/errors.hpp"

namespace silo {

class Section {
 public:
  Section(const YAML::Node& node, std::string path, const std::string& source)
      : node_(node), path_(std::move(path)), source_(source) {
    if (!node_.IsMap()) fail(path_.empty() ? "the scene" : path_, "expected a mapping of keys");
  }

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw InputError(source_ + ": " + key + ": " + what);
  }
  std::string key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }

  bool has(const std::string& k) const { return bool(node_[k]); }

  YAML::Node raw(const std::string& k) {
    seen_.insert(k);
    YAML::Node n = node_[k];
    if (!n) fail(key(k), "missing key");
    return n;
  }

  double number(const std::string& k) {
    YAML::Node n = raw(k);
    try {
      double v = n.as<double>();
      if (!std::isfinite(v)) fail(key(k), "expected a finite number");
      return v;
    } catch (const YAML::Exception&) {
      fail(key(k), "expected a number, got '" + n.as<std::string>("?") + "'");
    }
  }
  // A number with a lower bound (strict or not).
  double positive(const std::string& k) {
    double v = number(k);
    if (!(v > 0)) fail(key(k), "expected a positive number, got " + fmt(v));
    return v;
  }
  double non_negative(const std::string& k) {
    double v = number(k);
    if (v < 0) fail(key(k), "expected a number >= 0, got " + fmt(v));
    return v;
  }
  long integer(const std::string& k, long min_value) {
    YAML::Node n = raw(k);
    long v;
    try {
      v = n.as<long>();
    } catch (const YAML::Exception&) {
      fail(key(k), "expected an integer, got '" + n.as<std::string>("?") + "'");
    }
    if (v < min_value) fail(key(k), "expected an integer >= " + std::to_string(min_value) + ", got " + std::to_string(v));
    return v;
  }
  std::string word(const std::string& k, const std::set<std::string>& allowed) {
    YAML::Node n = raw(k);
    std::string v = n.as<std::string>("");
    if (!allowed.count(v)) {
      std::string list;
      for (auto& a : allowed) list += (list.empty() ? "" : " | ") + a;
      fail(key(k), "expected one of " + list + ", got '" + v + "'");
    }
    return v;
  }
  Section sub(const std::string& k) { return Section(raw(k), key(k), source_); }

  void finish() const {
    for (auto it = node_.begin(); it != node_.end(); ++it) {
      std::string k = it->first.as<std::string>();
      if (!seen_.count(k)) fail(key(k), "unknown key");
    }
  }

  static std::string fmt(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  }

 private:
  YAML::Node node_;
  std::string path_;
  const std::string& source_;
  std::set<std::string> seen_;
};

}  // namespace silo
