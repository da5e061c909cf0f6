# The tracked stop of world 2 (docs/benchmark.md, "World 2"; docs/detector.md, "The target
# track"): configs/track.yaml on the world-2 CSASR's searches of the world-2 benchmark,
# without the union refit (chosen on val: R@30 53.42 without against 52.80 with it; the
# threshold is the grid's largest). Every key maps onto TrackFitConfig. Fitted by
#   aos_fit_detector --track --benchmark DIR2 --model models/world2/detector.json \
#     --config configs/track_world2.yaml --out models/world2/track.json --threads 2
format_version: 1
searches: ../models/world2/searches/csasr_train_t30.jsonl
val_searches: ../models/world2/searches/csasr_val_t30.jsonl
thresholds: [0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8]
track:
  max_tracks: 8
  max_views: 16
  max_candidates: 4
  gate_iou: 0.05
  gate_center_m: 0.30
  gate_radius_share: 1.0
  view_weight_power: 2.0
  union_refit: false       # the views' boxes averaged, not widened to the union's points
  union_quantile: 0.05
  voxel_m: 0.02
  voxel_capacity: 2048
  miss_penalty: 1.0
  miss_max_range_m: 4.0
  view_log_odds_max: 6.0
controller: {hidden: 32, l2: 1.0e-4, delta: 1.0, max_iterations: 300, seed: 3}
