#pragma once
// Reading a YAML config strictly: every key known, every value typed and in range, and
// every error "SOURCE: key 'a.b': problem" (shared by the training configs).

#include <functional>
#include <map>
#include <string>
#include <type_traits>

#include <yaml-cpp/yaml.h>

#include "src/common/error.h"
#include "train/optimizer.h"

namespace aos::train {

class ConfigReader {
 public:
  using Handler = std::function<void(const YAML::Node&, const std::string&)>;

  explicit ConfigReader(std::string source) : source_(std::move(source)) {}
  /// The document of `text`; "SOURCE:LINE: not valid YAML: ..." when it is not YAML.
  static YAML::Node parse(const std::string& text, const std::string& source) {
    try {
      return YAML::Load(text);
    } catch (const YAML::Exception& e) {
      throw InputError(source + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
    }
  }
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
  // Handlers that store a checked value (for map()).
  Handler into(int& out, int lo, int hi) const {
    return [this, &out, lo, hi](const YAML::Node& n, const std::string& k) { out = integer(n, k, lo, hi); };
  }
  Handler into(double& out, double lo, double hi) const {
    return [this, &out, lo, hi](const YAML::Node& n, const std::string& k) { out = number(n, k, lo, hi); };
  }
  Handler into(bool& out) const {
    return [this, &out](const YAML::Node& n, const std::string& k) { out = get<bool>(n, k); };
  }
  /// An optimiser's mapping: method (adam | rmsprop), learning_rate, beta1, beta2,
  /// epsilon, max_gradient_norm.
  Handler optimizer(OptimizerOptions& o) const {
    return [this, &o](const YAML::Node& n, const std::string& k) {
      map(n, k, {{"method", [this, &o](const YAML::Node& v, const std::string& kk) {
                    o.method = get<std::string>(v, kk);
                    if (o.method != "adam" && o.method != "rmsprop") fail(kk, "expected adam or rmsprop, got '" + o.method + "'");
                  }},
                 {"learning_rate", into(o.learning_rate, 1e-9, 1.0)},
                 {"beta1", into(o.beta1, 0.0, 0.999999)},
                 {"beta2", into(o.beta2, 0.0, 0.999999)},
                 {"epsilon", into(o.epsilon, 1e-12, 1.0)},
                 {"max_gradient_norm", into(o.max_gradient_norm, 0.0, 1e6)}});
    };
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
