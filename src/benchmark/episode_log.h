#pragma once
// Episode logs: one JSON object a line (docs/formats.md, "Episode log").

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "src/benchmark/episode.h"

namespace aos::benchmark {

/// One line (no newline) for a record.
std::string episode_json_line(const EpisodeRecord& record);

/// Parses a log; `source` names the file in errors "SOURCE:LINE: problem".
/// @throws InputError for malformed JSON, missing or mistyped fields, bad boxes.
std::vector<EpisodeRecord> parse_episode_log(std::string_view text, const std::string& source);
std::vector<EpisodeRecord> read_episode_log(const std::filesystem::path& path);

/// Recomputes every step's IoU with the exact method (returns how many changed by more
/// than 1e-12).
int rescore_exact(std::vector<EpisodeRecord>& records);

/// Budgets "10,20,30" as integers >= 1.
/// @throws InputError "--T: expected positive integers like 10,20,30, got '...'".
std::vector<int> parse_budgets(const std::string& text);

/// The subsets of a report: "all", the three difficulties, then the six target categories.
const std::vector<std::string>& report_subsets();
/// How many of report_subsets() come before the categories ("all" and the difficulties).
inline constexpr std::size_t kSubsetsBeforeCategories = 4;

/// A markdown table of R, MIoU, MEL, SPL at each budget, overall and per difficulty, and
/// per target category when `by_category` (rows of empty subsets are left out).
std::string metrics_table(const std::vector<EpisodeRecord>& records, const std::vector<int>& budgets,
                          bool by_category = false);

}  // namespace aos::benchmark
