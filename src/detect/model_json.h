#pragma once
// The JSON pieces every model file of src/detect/ shares (docs/formats.md): float32 values
// written with 9 significant digits (they parse back to the same bits), matrices as lists
// of rows, perceptrons, and a reader whose errors name the file and the field.

#include <cmath>
#include <cstdio>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "src/common/error.h"
#include "src/common/fnv1a.h"
#include "src/common/mlp.h"

namespace aos::detect::model_json {

using Json = nlohmann::ordered_json;

// Floats as numbers that parse back to the same float32 (9 significant digits).
inline Json floats(const float* data, Eigen::Index n) {
  Json a = Json::array();
  for (Eigen::Index i = 0; i < n; ++i) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(data[i]));
    a.push_back(Json::parse(buf));
  }
  return a;
}

template <typename M>
Json matrix(const M& m) {  // row-major list of rows
  Json rows = Json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    Eigen::VectorXf row = m.row(r).transpose();
    rows.push_back(floats(row.data(), row.size()));
  }
  return rows;
}

inline Json vector(const Eigen::VectorXf& v) { return floats(v.data(), v.size()); }

inline Json mlp(const Mlp& m) {
  Json j;
  j["inputs"] = m.inputs();
  j["hidden"] = m.hidden();
  j["outputs"] = m.outputs();
  j["w1"] = matrix(m.w1);
  j["b1"] = vector(m.b1);
  j["w2"] = matrix(m.w2);
  j["b2"] = vector(m.b2);
  return j;
}

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}
  [[noreturn]] void fail(const std::string& field, const std::string& problem) const {
    throw InputError(source_ + ": field '" + field + "': " + problem);
  }
  const Json& at(const Json& j, const std::string& key, const std::string& path) const {
    if (!j.is_object() || !j.contains(key)) fail(path + key, "missing");
    return j.at(key);
  }
  int integer(const Json& j, const std::string& key, const std::string& path) const {
    const Json& v = at(j, key, path);
    if (!v.is_number_integer()) fail(path + key, "expected an integer");
    return v.get<int>();
  }
  float number(const Json& v, const std::string& field) const {
    if (!v.is_number()) fail(field, "expected a number");
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(field, "not finite");
    return static_cast<float>(d);
  }
  Eigen::VectorXf vector(const Json& v, const std::string& field, Eigen::Index size) const {
    if (!v.is_array()) fail(field, "expected an array");
    if (size >= 0 && static_cast<Eigen::Index>(v.size()) != size) {
      fail(field, "expected " + std::to_string(size) + " values, got " + std::to_string(v.size()));
    }
    Eigen::VectorXf out(v.size());
    for (size_t i = 0; i < v.size(); ++i) out(static_cast<Eigen::Index>(i)) = number(v[i], field + "[" + std::to_string(i) + "]");
    return out;
  }
  Eigen::MatrixXf matrix(const Json& v, const std::string& field, Eigen::Index rows, Eigen::Index cols) const {
    if (!v.is_array()) fail(field, "expected an array of rows");
    if (static_cast<Eigen::Index>(v.size()) != rows) {
      fail(field, "expected " + std::to_string(rows) + " rows, got " + std::to_string(v.size()));
    }
    Eigen::MatrixXf m(rows, cols);
    for (Eigen::Index r = 0; r < rows; ++r) m.row(r) = vector(v[r], field + "[" + std::to_string(r) + "]", cols).transpose();
    return m;
  }
  Mlp mlp(const Json& j, const std::string& path, int inputs, int outputs) const {
    const int in = integer(j, "inputs", path), hidden = integer(j, "hidden", path), out = integer(j, "outputs", path);
    if (in != inputs) fail(path + "inputs", "expected " + std::to_string(inputs) + ", got " + std::to_string(in));
    if (out != outputs) fail(path + "outputs", "expected " + std::to_string(outputs) + ", got " + std::to_string(out));
    if (hidden < 0 || hidden > 4096) fail(path + "hidden", "must be in 0..4096, got " + std::to_string(hidden));
    Mlp m = Mlp::zeros(inputs, hidden, outputs);
    if (hidden > 0) {
      m.w1 = matrix(at(j, "w1", path), path + "w1", hidden, inputs);
      m.b1 = vector(at(j, "b1", path), path + "b1", hidden);
    }
    m.w2 = matrix(at(j, "w2", path), path + "w2", outputs, hidden > 0 ? hidden : inputs);
    m.b2 = vector(at(j, "b2", path), path + "b2", outputs);
    return m;
  }

 private:
  std::string source_;
};


/// The JSON object of a model file's text, checked to be of `format` ("aos-track"): else
/// "SOURCE: not valid JSON (truncated or corrupt model file?)" or "SOURCE: not a WHAT
/// (field 'format' is not \"FORMAT\")".
/// The body checksum of a JSON model (docs/formats.md, "Checksums"): FNV-1a 64 of the
/// compact dump of the object without its "checksum" key, as 16 hex digits. A value read
/// back dumps the same (floats are written to parse back to the same double), so any
/// change to a value, a key or the order changes it; whitespace does not.
inline std::string body_checksum(const Json& j) {
  Json body = j;
  body.erase("checksum");
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(fnv1a_64(body.dump())));
  return hex;
}

/// The file's text: the object with its checksum as the last key.
inline std::string with_checksum(Json j) {
  j.erase("checksum");
  j["checksum"] = body_checksum(j);
  return j.dump(1) + "\n";
}

/// A model with a checksum must match it; one without (written before checksums) is read
/// as it is. @throws InputError "SOURCE: field 'checksum': ...".
inline void check_checksum(const Json& j, const std::string& source) {
  if (!j.contains("checksum")) return;
  if (!j["checksum"].is_string() || j["checksum"].get<std::string>() != body_checksum(j)) {
    throw InputError(source + ": field 'checksum': does not match the file's body (the file was changed or corrupted)");
  }
}

inline Json parse_model_object(const std::string& text, const std::string& source, const std::string& format,
                               const std::string& what) {
  Json j;
  try {
    j = Json::parse(text);
  } catch (const Json::exception&) {
    throw InputError(source + ": not valid JSON (truncated or corrupt model file?)");
  }
  if (!j.is_object()) throw InputError(source + ": not a " + what + " (expected a JSON object)");
  if (!j.contains("format") || j["format"] != format) {
    throw InputError(source + ": not a " + what + " (field 'format' is not \"" + format + "\")");
  }
  check_checksum(j, source);
  return j;
}

}  // namespace aos::detect::model_json
