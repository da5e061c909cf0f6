// aos_iou's --a/--b box strings, then the fast IoU of the box with itself (1 unless the
// box is too thin for doubles) and with a unit cube: finite and in [0, 1].
#include "geometry/box_iou.h"
#include "geometry/box_pair_csv.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  using namespace aos::geometry;
  aos::fuzz::result_or_input_error("--a", [&] {
    const OrientedBox a = parse_box_spec(aos::fuzz::as_text(data, size), "--a");
    const OrientedBox unit = box_from_yaw(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), 0.0);
    for (const OrientedBox* b : {&a, &unit}) {
      const double iou = box_iou_fast(a, *b).iou;
      aos::fuzz::require(std::isfinite(iou) && iou >= 0.0 && iou <= 1.0, "fast IoU in [0, 1]");
    }
  });
  return 0;
}
