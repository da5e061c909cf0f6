#pragma once
// JSON Lines reading shared by the sample and episode-log parsers (private to
// src/benchmark). Blank lines are skipped; a line that is not JSON, or a missing or
// mistyped field, is an InputError "SOURCE:LINE: problem".

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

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

}  // namespace aos::benchmark::internal
