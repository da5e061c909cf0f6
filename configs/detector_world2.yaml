# The learned detector and stop controller on world 2 (docs/detector.md, "World 2"): the keys
# of configs/detector.yaml, with the proposals' tolerances for world 2's noisy depth and the
# depth smoothed first. Every key maps onto DetectorFitConfig (train/detector_config.h);
# unknown keys are an error.
format_version: 1
seed: 20211020

# Views rendered per train sample (rooms 1-20 only).
views:
  start: true
  oracle_path: 4        # spread along the oracle's path, the final pose included
  viewpoint: 3          # the oracle's final pose after 1-2 random actions
  random_walk: 2        # after random_walk_steps random actions from the start
  random_walk_steps: 8
  random_free: 2        # uniform free poses, any yaw, horizon 0/30/60

# Extra views for the stop controller only: the planner walks mostly where the target is
# out of sight, where the detector's best proposal is a wrong object.
controller_views:
  random_walk: 8             # from the start, 1-30 random actions
  random_walk_max_steps: 30
  random_free: 8

# Proposal labels from the instance image.
labels:
  min_purity: 0.7
  min_coverage: 0.6
  ignore_coverage: 0.3
  negatives_per_view: 8

# Segmentation and grouping (src/detect/proposals.h).
proposals:
  floor_height_m: 0.015           # the floor's depth noise after smoothing: a few mm at 2-3 m
  ceiling_height_m: 2.3
  plane_tolerance_m: 0.003
  plane_tolerance_per_m: 0.004
  gap_m: 0.04
  gap_per_m: 0.03
  touch_m: 0.05
  touch_per_m: 0.04
  max_region_height_m: 1.7
  max_region_extent_m: 2.0
  min_segment_pixels: 4
  min_proposal_pixels: 12
  max_proposals: 600
  small_part_interior_pixels: 4   # small objects seen from afar become segments of their own
  small_part_trim: true           # ... without the thin strips (a shelf's front edge) they reach
  sharp_crease_deg: 45            # creases sharper than this join only where convex by a margin
  depth_smoothing_px: 2           # edge-aware 5-pixel mean in x then y (world 2's quantised depth)
  depth_smoothing_ratio: 0.05

# Softmax cross-entropy, class-balanced, L-BFGS (Ceres GradientProblemSolver).
classifier: {hidden: 64, l2: 1.0e-4, max_iterations: 300, seed: 1}
# Smooth-L1 (Ceres HuberLoss, delta 1 = 10 cm / 0.1 log / 0.1 rad), Levenberg-Marquardt.
box_head: {delta: 1.0, l2: 1.0e-3, max_iterations: 50}
# Two fully connected layers, smooth-L1 on the IoU, positives/negatives balanced.
controller: {hidden: 32, l2: 1.0e-4, delta: 1.0, max_iterations: 300, seed: 2}

# Smallest p(target) reported as a detection.
presence_threshold: 0.05
# Which proposal is the detection (docs/detector.md): 0 = the most likely one; W in (0, 1]:
# of those with p(target) >= W x the largest, the one with the best predicted IoU.
selection_within: 0
# The box heads' inputs: 1, or 2 = also the logs of the visible extents.
box_input_version: 1
# 0, or F: the box frame's footprint leaves out the points less than F x a region's height above its base.
frame_base_trim: 0
