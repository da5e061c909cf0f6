#pragma once
// The three kinds of failure in AOS (see docs/design.md):
//  - a broken internal invariant: AOS_DEMAND(cond) aborts with file and line;
//  - bad user input (file, flag, field, NaN): throw aos::InputError whose message names
//    the file, line, field and value; CLI mains print it on one line and exit with 2;
//  - an expected outcome (no convergence, target not visible): a status in a result struct.

#include <stdexcept>
#include <string>
#include <string_view>

namespace aos {

/// `text` fit for one line of a message: control characters written as \n, \t, \xHH and
/// anything past `max_chars` cut to "...". Messages echo what the user wrote, and that
/// may hold newlines or binary bytes.
std::string one_line(std::string_view text, size_t max_chars = 4096);

/// Thrown for bad user input. The message is complete and fit to print as is: always one
/// line (one_line is applied to it), so that a tool's error is exactly one line.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(one_line(message)) {}
};

/// Formats a double with 17 significant digits ("nan", "inf", "-inf" for non-finite
/// values) so that messages and outputs round-trip exactly.
std::string format_double(double value);

/// Formats a double the shortest way that still round-trips (used in error messages,
/// where "-1" reads better than "-1.0000000000000000").
std::string format_short(double value);

namespace internal {
[[noreturn]] void demand_failed(const char* condition, const char* file, int line);
}  // namespace internal

}  // namespace aos

#define AOS_DEMAND(condition)                                            \
  do {                                                                   \
    if (!(condition)) {                                                  \
      ::aos::internal::demand_failed(#condition, __FILE__, __LINE__);    \
    }                                                                    \
  } while (false)
