# aos_train_planner (docs/baselines.md, "Nav"): configs/planner.yaml (the default planner, CSASR)
# with the navigation reward of the Nav baseline [26] instead of the active search reward:
# reaching the benchmark's good view of the target (the oracle's goal test: 0.5-2.5 m from
# its centre, at least 40 % of it visible, exact visibility) pays +1; no IoU term. Its imitation stage is its own network's, which is CSASR's:
# the network, encoder, seed and pretrain settings below are planner.yaml's (tested), so
# `aos_train_planner --pretrain` with this config is models/planner_bc.bin's recipe.
# Evaluated like every row, with the learned detector and stop (aos_eval --method nav).
#
# The default planner's notes:
# The paper's values (PlannerConfig's defaults, docs/planner.md) except two A2C settings chosen
# on val ("Training objectives"): the timeout comes at the evaluation's T = 30 instead of
# T_max = 100, and gamma is 0.95 instead of 0.99.
format_version: 1
seed: 20211020
stop_action: false        # true: NC-CSASR (a 9th action "Stop" instead of the controller)
encoder: 1                # observation features (docs/planner.md): 1 = this frame only, 2 = + spatial memory
network:
  visual: 512             # FC after the observation features (paper: 512)
  word: 512               # target embedding (paper: 512)
  hidden: 256             # LSTM state (not given in the paper)
  time: 32                # time-step embedding (paper: 32)
reward:
  success_iou: 0.25       # R_a = IoU / 0.5 + 0.5 above this (paper Eq. 1)
  cost_weight: 0.001      # lambda (paper: 1e-3; 0 = ASR)
  step_cost: -1           # R_c
  timeout: -1             # R_a at T_max without success
  wrong_stop: -1          # stop_action or end_on controller: a stop at IoU <= 0.25
  end_on: truth           # truth: IoU > success_iou ends an episode (paper); controller: the learned controller's stop
  max_steps: 100          # T_max
  timeout_at: 30          # the timeout's -1 after 30 actions (the paper: at T_max)
  goal: view_region       # search: the detector's box (Eq. 1); view_region: the Nav baseline's good-view region
a2c:
  envs: 16
  chunks: 2
  rollout: 20             # k-step returns
  gamma: 0.95             # the paper: 0.99
  entropy: 0.01           # alpha
  value: 0.5              # beta
  gae: false
  gae_lambda: 0.95
  env_steps: 600000
  checkpoint_every: 50
  value_warmup_updates: 25  # updates that fit the value head only (policy held)
  val_episodes: 96
  optimizer: {method: adam, learning_rate: 0.00025, beta1: 0.9, beta2: 0.999, epsilon: 1.0e-8, max_gradient_norm: 0.5}
pretrain:
  bc_epochs: 6
  dagger_rounds: 3
  dagger_episodes: 480
  dagger_epochs: 3
  rollout_max_steps: 40
  batch: 32
  optimizer: {method: adam, learning_rate: 0.001, beta1: 0.9, beta2: 0.999, epsilon: 1.0e-8, max_gradient_norm: 1.0}
