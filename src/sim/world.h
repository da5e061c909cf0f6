#pragma once
// The world a scene is made in (docs/simulator.md, "World 2"). World 1 is the original
// simulator, frozen byte for byte: flat light baked per face, exact depth, 10-21
// distractors. World 2 adds light from a ceiling lamp and the window with baked shadows,
// sensor noise, more clutter with lookalikes of the targets, occluders beside the target,
// a wider spread of target sizes and, optionally, actuation noise. Every field below has
// its YAML key in the benchmark config's `world2:` section (configs/benchmark_world2.yaml).

#include <cstdint>
#include <string>
#include <vector>

namespace aos::sim {

/// AI2-THOR's RandomizeLighting, per light: the intensity scaled by a brightness and the
/// colour an HSV tint (value 1) of a random hue and saturation.
struct LightingOptions {
  double brightness_min = 0.5, brightness_max = 1.5;
  double saturation_min = 0.5, saturation_max = 1.0;
  /// The ceiling lamp (0.2 m below the ceiling, over the room's middle) at brightness 1.
  double ceiling_intensity = 0.75;
  /// Direct sun through the window at brightness 1, and the window's diffuse sky light.
  double sun_intensity = 1.1, sky_intensity = 0.5;
  /// Light from every direction (bounced light), not shadowed.
  double ambient = 0.22;
  /// Exposure, per sample: the image is multiplied by a log-uniform draw in this range.
  double exposure_min = 0.6, exposure_max = 1.5;
  /// Faces longer than this are cut into a grid before the light is baked per vertex, so
  /// that shadows on floors, walls and large furniture have this resolution.
  double bake_cell_m = 0.6;
};

/// The sensor (habitat-sim's noise models, docs/simulator.md): the Redwood depth model of
/// Choi et al. 2015 and Gaussian RGB noise, both scaled by noise_multiplier (0: clean).
struct SensorNoiseOptions {
  double noise_multiplier = 1.0;
  double rgb_sigma = 0.2, rgb_intensity = 0.1;  ///< (N * sigma) * intensity, on RGB in 0..1.
  double depth_pixel_jitter_px = 0.25;          ///< N(0, 1) * this * multiplier, x and y.
  double depth_disparity_sigma = 0.027778;      ///< in disparity units (35.130 / d).
  double depth_max_m = 10.0;                    ///< no return at and past this depth.
  /// Missing depth at discontinuities: a pixel whose right or lower neighbour is nearer by
  /// more than this share of its depth has no return (the projector's shadow). 0: off.
  double discontinuity_ratio = 0.06;
};

/// More objects, and harder ones.
struct ClutterOptions {
  int distractors_min = 20, distractors_max = 35;  ///< drawn per sample, inclusive.
  /// Share of the distractors that are lookalikes of a target category (vases and
  /// figurines, jugs and kettles, bins, magazines, storage crates, flowers in a pot).
  double lookalike_share = 0.4;
  double other_target_share = 0.15;  ///< Share that are other target categories.
  /// Probability that an occluder stands beside the target on its support, between it and
  /// the room's middle, 40-90 % of its height.
  double occluder_probability = 0.6;
  /// The target's scale is drawn log-uniform in this range (sizes stay realistic).
  double target_scale_min = 0.7, target_scale_max = 1.3;
};

/// The LoCoBot ILQR actuation noise of habitat-sim (pyrobot_noisy_controls.py), scaled.
struct ActuationNoiseOptions {
  double multiplier = 0.0;  ///< 0: exact actions, the paper's AI2-THOR (the default).
};

struct WorldOptions {
  int world = 1;  ///< 1 or 2.
  LightingOptions light;
  SensorNoiseOptions sensor;
  ClutterOptions clutter;
  ActuationNoiseOptions actuation;

  /// A canonical text of the world-2 fields (what the benchmark's config hash covers); empty
  /// for world 1, so that world 1's hashes are unchanged.
  std::string canonical() const;
};

/// Every number of world 2's options by its config key, `section.key` (section "" for
/// actuation_noise): one table for the YAML reader, the manifest and the canonical text.
struct WorldField {
  const char* section;
  const char* key;
  double* real;     ///< one of the two is set
  int* integer;
};
std::vector<WorldField> world2_fields(WorldOptions& options);

/// The options of world `world` at their defaults. @throws InputError unless 1 or 2.
WorldOptions world_defaults(int world);

}  // namespace aos::sim
