// aos_iou's box-pair CSV in its three layouts (the header tells them apart), then the
// fast and the exact IoU of the first pairs: both finite and in [0, 1].
#include "geometry/box_iou.h"
#include "geometry/box_pair_csv.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  using namespace aos::geometry;
  if (size == 0) return 0;
  // The first byte picks what the caller accepts (boxes or corners); the rest is the file.
  const BoxCsvFormat format = (data[0] & 1) ? BoxCsvFormat::kCorners : BoxCsvFormat::kBoxes;
  const std::string_view text = aos::fuzz::as_text(data + 1, size - 1);
  aos::fuzz::result_or_input_error("pairs.csv", [&] {
    const BoxPairTable table = parse_box_pairs_csv(text, "pairs.csv", format);
    for (size_t i = 0; i < table.rows.size() && i < 4; ++i) {
      const IouResult fast = box_iou_fast(table.rows[i].a, table.rows[i].b);
      aos::fuzz::require(std::isfinite(fast.iou) && fast.iou >= 0.0 && fast.iou <= 1.0, "fast IoU in [0, 1]");
      if (i == 0) {
        const IouResult exact = box_iou_exact(table.rows[i].a, table.rows[i].b);
        aos::fuzz::require(std::isfinite(exact.iou) && exact.iou >= 0.0 && exact.iou <= 1.0, "exact IoU in [0, 1]");
      }
    }
  });
  return 0;
}
