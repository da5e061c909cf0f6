#pragma once
// The feature vector of a proposal (docs/detector.md, "Features"): what the classifier,
// the box head and the stop controller see of a region. Built from the additive region
// statistics alone, so every proposal costs the same few dozen operations.

#include <array>
#include <string_view>

#include "src/detect/proposals.h"

namespace aos::detect {

/// Bumped whenever a feature's definition changes; model files record it.
inline constexpr int kFeatureVersion = 1;
inline constexpr int kRegionFeatureCount = 52;

using RegionFeatures = std::array<float, kRegionFeatureCount>;

/// Short names of the features, in order (for the docs and the model file).
const std::array<std::string_view, kRegionFeatureCount>& region_feature_names();

/// Features of a region seen by a camera at `camera_W` in an image of the given size.
RegionFeatures region_features(const RegionStats& s, const Eigen::Vector3f& camera_W, int width, int height);

}  // namespace aos::detect
