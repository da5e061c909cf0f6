# aos_train_planner (docs/baselines.md, "TD-RL"): TD-RL's first form, kept as the method
# td-rl-features: the target is given as the target-free features (encoder 3: the detector's
# class evidence, depth, pose) of a rendered view of another instance of the category, from
# a train room, through the observation's own FC (siamese), instead of the target's word
# embedding. The td-rl method (configs/baselines/td_rl.yaml) gives it as the image itself
# through the CNN encoder, as [41] does. Actor-critic (A2C) with CSASR's reward, schedule and
# budget: imitation pretraining with this config (aos_train_planner --pretrain), then 600k
# A2C env steps. Evaluated with the learned detector and stop (aos_eval --method td-rl-features).
format_version: 1
seed: 20211020
stop_action: false        # true: NC-CSASR (a 9th action "Stop" instead of the controller)
encoder: 3                # the target-free observation features (docs/planner.md): TD-RL is not told the target class
network:
  visual: 512             # FC after the observation features (paper: 512)
  word: 512               # the target image's branch: the observation's FC (word = visual)
  hidden: 256             # LSTM state (not given in the paper)
  time: 32                # time-step embedding (paper: 32)
  target_images_per_category: 8   # TD-RL: the target as one of 8 views a category (train rooms), siamese
reward:
  success_iou: 0.25       # R_a = IoU / 0.5 + 0.5 above this (paper Eq. 1)
  cost_weight: 0.001      # lambda (paper: 1e-3; 0 = ASR)
  step_cost: -1           # R_c
  timeout: -1             # R_a at T_max without success
  wrong_stop: -1          # stop_action or end_on controller: a stop at IoU <= 0.25
  end_on: truth           # truth: IoU > success_iou ends an episode (paper); controller: the learned controller's stop
  max_steps: 100          # T_max
  timeout_at: 30          # the timeout's -1 after 30 actions (the paper: at T_max)
  goal: search            # the active search reward (Eq. 1), as CSASR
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
