#pragma once
// The shipped learned detector (models/detector.json), loaded once per test binary, for
// tests that run the learned agent or its training on real frames.
#include <filesystem>
#include <memory>

#include "src/detect/detector_model.h"

namespace aos::testing_support {

inline std::shared_ptr<const detect::DetectorModel> shipped_detector() {
  static const auto model = std::make_shared<const detect::DetectorModel>(
      detect::read_detector_model(std::filesystem::path(AOS_SOURCE_DIR) / "models" / "detector.json"));
  return model;
}

}  // namespace aos::testing_support
