#include "src/sim/world.h"

#include <cstdio>

#include "src/common/error.h"

namespace aos::sim {

WorldOptions world_defaults(int world) {
  if (world != 1 && world != 2) throw InputError("world must be 1 or 2, got " + std::to_string(world));
  WorldOptions o;
  o.world = world;
  return o;
}

std::vector<WorldField> world2_fields(WorldOptions& w) {
  return {
      {"light", "brightness_min", &w.light.brightness_min, nullptr},
      {"light", "brightness_max", &w.light.brightness_max, nullptr},
      {"light", "saturation_min", &w.light.saturation_min, nullptr},
      {"light", "saturation_max", &w.light.saturation_max, nullptr},
      {"light", "ceiling_intensity", &w.light.ceiling_intensity, nullptr},
      {"light", "sun_intensity", &w.light.sun_intensity, nullptr},
      {"light", "sky_intensity", &w.light.sky_intensity, nullptr},
      {"light", "ambient", &w.light.ambient, nullptr},
      {"light", "exposure_min", &w.light.exposure_min, nullptr},
      {"light", "exposure_max", &w.light.exposure_max, nullptr},
      {"light", "bake_cell_m", &w.light.bake_cell_m, nullptr},
      {"sensor", "noise_multiplier", &w.sensor.noise_multiplier, nullptr},
      {"sensor", "rgb_sigma", &w.sensor.rgb_sigma, nullptr},
      {"sensor", "rgb_intensity", &w.sensor.rgb_intensity, nullptr},
      {"sensor", "depth_pixel_jitter_px", &w.sensor.depth_pixel_jitter_px, nullptr},
      {"sensor", "depth_disparity_sigma", &w.sensor.depth_disparity_sigma, nullptr},
      {"sensor", "depth_max_m", &w.sensor.depth_max_m, nullptr},
      {"sensor", "discontinuity_ratio", &w.sensor.discontinuity_ratio, nullptr},
      {"clutter", "distractors_min", nullptr, &w.clutter.distractors_min},
      {"clutter", "distractors_max", nullptr, &w.clutter.distractors_max},
      {"clutter", "lookalike_share", &w.clutter.lookalike_share, nullptr},
      {"clutter", "other_target_share", &w.clutter.other_target_share, nullptr},
      {"clutter", "occluder_probability", &w.clutter.occluder_probability, nullptr},
      {"clutter", "target_scale_min", &w.clutter.target_scale_min, nullptr},
      {"clutter", "target_scale_max", &w.clutter.target_scale_max, nullptr},
      {"", "actuation_noise", &w.actuation.multiplier, nullptr},
  };
}

std::string WorldOptions::canonical() const {
  if (world == 1) return "";
  WorldOptions copy = *this;
  std::string s = "world=" + std::to_string(world) + "\n";
  char line[160];
  for (const WorldField& f : world2_fields(copy)) {
    const double value = f.real != nullptr ? *f.real : static_cast<double>(*f.integer);
    std::snprintf(line, sizeof line, "world2.%s%s%s=%.17g\n", f.section, *f.section ? "." : "", f.key, value);
    s += line;
  }
  return s;
}

}  // namespace aos::sim
