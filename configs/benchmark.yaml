# The AOS benchmark (docs/benchmark.md). Every key maps onto BenchmarkConfig
# (src/benchmark/benchmark_config.h); unknown keys are an error.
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
