# The tracked stop (docs/detector.md, "The target track"): the target tracker's options and
# the track controller's fit. Every key maps onto TrackFitConfig (train/track_training.h);
# unknown keys are an error. Fitted by
#   aos_fit_detector --track --benchmark DIR --model models/detector.json --out models/track.json
format_version: 1

# CSASR's searches of the train split without a stop (T = 30), replayed step by step
# (models/searches/README.md), and of the val split, on which the stop threshold is chosen
# (the largest R@30 of `thresholds`, the smallest on ties). Read from this file's folder.
searches: ../models/searches/csasr_train_t30.jsonl
val_searches: ../models/searches/csasr_val_t30.jsonl
thresholds: [0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8]

track:
  max_tracks: 8            # live tracks; a new one replaces the weakest beyond
  max_views: 16            # views kept per track (the least confident dropped beyond)
  max_candidates: 4        # a frame's most likely proposals of the target considered
  gate_iou: 0.05           # association: IoU with the track's fused box at least this...
  gate_center_m: 0.30      # ...or the centres this close (horizontally)...
  gate_radius_share: 1.0   # ...and within this share of the larger footprint half-diagonal
  view_weight_power: 2.0   # a view weighs max(its predicted IoU, 0.02)^power in the fused box
  union_refit: false       # widen the fused box to the union of the views' points (off: chosen
  union_quantile: 0.05     # on val, R@30 91.61 without against 89.96 with it) between these quantiles
  voxel_m: 0.02            # the union's voxels (doubled whenever the grid fills)
  voxel_capacity: 2048     # voxels a track holds: its memory bound
  miss_penalty: 1.0        # log-odds taken per frame that should have seen the track and did not
  miss_max_range_m: 4.0
  view_log_odds_max: 6.0   # each view's log-odds of p(target) clipped to +-this

# Two fully connected layers (32 ReLU, 1), smooth-L1 on the IoU of the track's fused box,
# positives and negatives balanced, Ceres L-BFGS.
controller: {hidden: 32, l2: 1.0e-4, delta: 1.0, max_iterations: 300, seed: 3}
