# The AOS benchmark in world 2 (docs/benchmark.md, docs/simulator.md "World 2"): the keys
# of configs/benchmark.yaml with the same rooms, splits, seed and actions, plus `world: 2`
# and its `world2:` section. Every key maps onto BenchmarkConfig / sim::WorldOptions;
# unknown keys are an error.
format_version: 1
seed: 20211020

# The paper's splits: 5,845 samples from 30 living rooms, no room in two splits.
splits:
  train: {rooms: [1, 20], samples: 3991, fixed_start: false, max_oracle_length: 60}
  val:   {rooms: [21, 25], samples: 966, fixed_start: true, max_oracle_length: 30}
  test:  {rooms: [26, 30], samples: 888, fixed_start: true, max_oracle_length: 30}

# What "sees the target well" means for the oracle.
oracle:
  min_visible_fraction: 0.4    # of the target's camera-facing surface (exact visibility)
  min_range_m: 0.5             # horizontal camera-to-target range
  max_range_m: 2.5
  viewpoint_tolerance_m: 0.5   # distance to the nearest good viewpoint
  max_expansions: 400000

# The Ipopt viewpoint optimiser (solvers/viewpoint_optimizer.h), started from the best
# candidate of a ring search around the target (one start: Ipopt solves are serialised).
optimizer:
  starts: 1
  max_iterations: 15
  tolerance: 1.0e-5

# Difficulty from the start view and the oracle length.
difficulty:
  easy_max_oracle_length: 4    # easy: target within or near the view, few actions
  easy_near_view_deg: 67.5     # "near the view": within this of the optical axis
  moderate_max_oracle_length: 12   # moderate: a few actions; longer is hard

visibility_samples: 128
max_start_attempts: 12
max_scene_attempts: 8

world: 2
world2:
  light:                        # AI2-THOR's RandomizeLighting per light, baked with shadows
    brightness_min: 0.5
    brightness_max: 1.5
    saturation_min: 0.5         # HSV tint of a random hue, value 1
    saturation_max: 1.0
    ceiling_intensity: 0.75     # the lamp 0.2 m below the ceiling (ProcTHOR's 0.75)
    sun_intensity: 1.1          # direct sun through the window
    sky_intensity: 0.5          # the window's diffuse light
    ambient: 0.22               # bounced light, unshadowed
    exposure_min: 0.6           # per sample, log-uniform
    exposure_max: 1.5
    bake_cell_m: 0.6            # light resolution on floors, walls and large furniture
  sensor:                       # habitat-sim's RedwoodDepthNoiseModel and GaussianNoiseModel
    noise_multiplier: 1.0       # scales both; 0 is a clean sensor
    rgb_sigma: 0.2
    rgb_intensity: 0.1          # habitat-challenge's intensity_constant
    depth_pixel_jitter_px: 0.25
    depth_disparity_sigma: 0.027778
    depth_max_m: 10.0
    discontinuity_ratio: 0.06
  clutter:
    distractors_min: 20
    distractors_max: 35
    lookalike_share: 0.4        # figurines, jugs, kettles, bins, magazines, crates, flowers
    other_target_share: 0.15
    occluder_probability: 0.6   # an object beside the target, towards the room's middle
    target_scale_min: 0.7
    target_scale_max: 1.3
  actuation_noise: 0.0          # LoCoBot ILQR (pyrobot_noisy_controls.py); off, as the paper
