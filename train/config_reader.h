#pragma once
// Reading a YAML config strictly: every key known, every value typed and in range, and
// every error "SOURCE: key 'a.b': problem" (shared by the training configs).

#include <functional>
#include <map>
#include <string>
#include <type_traits>

#include <yaml-cpp/yaml.h>

#include "src/common/error.h"

namespace aos::train {

class ConfigReader {
 public:
  explicit ConfigReader(std::string source) : source_(std::move(source)) {}
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw InputError(source_ + ": key '" + key + "': " + problem);
  }
  template <typename T>
  T get(const YAML::Node& n, const std::string& key) const {
    try {
      return n.as<T>();
    } catch (const YAML::Exception&) {
      fail(key, std::string("expected a ") +
                    (std::is_same_v<T, bool> ? "boolean" : std::is_integral_v<T> ? "integer" : "number"));
    }
  }
  int integer(const YAML::Node& n, const std::string& key, int lo, int hi) const {
    const long long v = get<long long>(n, key);
    if (v < lo || v > hi) fail(key, "must be in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got " + std::to_string(v));
    return static_cast<int>(v);
  }
  double number(const YAML::Node& n, const std::string& key, double lo, double hi) const {
    const double v = get<double>(n, key);
    if (!(v >= lo && v <= hi)) fail(key, "must be in [" + format_short(lo) + ", " + format_short(hi) + "], got " + format_short(v));
    return v;
  }
  // Calls on[key] for every key of the mapping; unknown keys fail.
  void map(const YAML::Node& node, const std::string& path,
           const std::map<std::string, std::function<void(const YAML::Node&, const std::string&)>>& on) const {
    if (!node.IsMap()) fail(path.empty() ? "(top level)" : path, "expected a mapping");
    for (const auto& kv : node) {
      if (!kv.first.IsScalar()) fail(path.empty() ? "(top level)" : path, "a key that is not a name (a list or a mapping)");
      const std::string key = kv.first.as<std::string>();
      const std::string full = path.empty() ? key : path + "." + key;
      const auto it = on.find(key);
      if (it == on.end()) fail(full, "unknown key");
      it->second(kv.second, full);
    }
  }

 private:
  std::string source_;
};


}  // namespace aos::train
