#pragma once
// JSON Lines reading and the yaw-box record shared by the sample and episode-log parsers
// (private to src/benchmark). Blank lines are skipped; a line that is not JSON, or a
// missing or mistyped field, is an InputError "SOURCE:LINE: problem".

#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <utility>

#include <nlohmann/json.hpp>

#include "geometry/oriented_box.h"
#include "src/common/error.h"

namespace aos::benchmark::internal {

/// Calls parse(json, where) for every non-blank line; `where` is "SOURCE:LINE".
template <typename Parse>
void for_each_json_line(std::string_view text, const std::string& source, Parse&& parse) {
  int line_number = 0;
  while (!text.empty()) {
    const size_t newline = text.find('\n');
    const std::string line(text.substr(0, newline));
    text = newline == std::string_view::npos ? std::string_view() : text.substr(newline + 1);
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = source + ":" + std::to_string(line_number);
    nlohmann::ordered_json json;
    try {
      json = nlohmann::ordered_json::parse(line);
    } catch (const nlohmann::ordered_json::exception&) {
      throw InputError(where + ": not valid JSON");
    }
    try {
      parse(json, where);
    } catch (const nlohmann::ordered_json::exception& e) {
      throw InputError(where + ": " + e.what());
    }
  }
}

/// Field `key` of `j` as an integer of type T: a JSON integer within T's range. A float
/// (2.5, or 6.5e20, whose conversion would be undefined) or an out-of-range integer is an
/// InputError "WHERE: field 'key': problem" (found by tests/fuzz/fuzz_samples).
template <typename T>
T integer_at(const nlohmann::ordered_json& j, const char* key, const std::string& where) {
  const auto& v = j.at(key);
  if (!v.is_number_integer()) throw InputError(where + ": field '" + key + "': not an integer");
  const bool fits = v.is_number_unsigned() ? std::cmp_less_equal(v.get<std::uint64_t>(), std::numeric_limits<T>::max())
                                           : std::in_range<T>(v.get<std::int64_t>());
  if (!fits) throw InputError(where + ": field '" + key + "': " + v.dump() + " is out of range");
  return v.is_number_unsigned() ? static_cast<T>(v.get<std::uint64_t>()) : static_cast<T>(v.get<std::int64_t>());
}

/// {"center": [x, y, z], "size": [sx, sy, sz], "yaw": radians} (docs/formats.md).
inline nlohmann::ordered_json yaw_box_json(const geometry::OrientedBox& box, double yaw) {
  return nlohmann::ordered_json{{"center", {box.center.x(), box.center.y(), box.center.z()}},
                                {"size", {box.size.x(), box.size.y(), box.size.z()}},
                                {"yaw", yaw}};
}

/// The box of a yaw_box_json record. @throws InputError "WHERE: problem".
inline geometry::OrientedBox yaw_box_from_json(const nlohmann::ordered_json& j,
                                               const std::string& where) {
  try {
    const auto& c = j.at("center");
    const auto& s = j.at("size");
    if (c.size() != 3 || s.size() != 3) throw InputError("center and size need 3 numbers");
    return geometry::box_from_yaw({c[0].get<double>(), c[1].get<double>(), c[2].get<double>()},
                                  {s[0].get<double>(), s[1].get<double>(), s[2].get<double>()},
                                  j.at("yaw").get<double>());
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  } catch (const nlohmann::ordered_json::exception& e) {
    throw InputError(where + ": " + e.what());
  }
}

}  // namespace aos::benchmark::internal
