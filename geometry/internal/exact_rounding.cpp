#include "geometry/internal/exact_rounding.h"

#include <cmath>
#include <cstdint>
#include <cstring>

namespace aos::geometry::internal {

double round_to_nearest(const mpq_class& q) {
  const double truncated = q.get_d();
  if (mpq_class(truncated) == q) return truncated;
  const double away = std::nextafter(truncated, sgn(q) > 0 ? HUGE_VAL : -HUGE_VAL);
  const mpq_class error_truncated = abs(q - mpq_class(truncated));
  const mpq_class error_away = abs(q - mpq_class(away));
  if (error_truncated < error_away) return truncated;
  if (error_away < error_truncated) return away;
  std::uint64_t bits;  // tie: the even significand
  std::memcpy(&bits, &truncated, sizeof bits);
  return (bits & 1U) == 0 ? truncated : away;
}

}  // namespace aos::geometry::internal
