# aos_train_baseline --method cmp (docs/baselines.md, "CMP"): the CMP baseline [18] on AOS.
# An egocentric top-down map from depth and egomotion (with the learned detector's target
# reports and its evidence for the target category), read at two scales, a two-scale value
# iteration planner told its goal (per-category reward maps, the category in the head),
# imitation of the A* expert with DAgger (--pretrain), then A2C on CSASR's reward for
# CSASR's 600,000 env steps (--init from the DAgger model): the fair-competitors protocol.
method: cmp
seed: 20170428
map:
  cell_m: 0.25            # one cell per move (the lattice's step)
  size: 15                # cells along each crop's side: 3.75 m fine, the agent in the centre
  scale: 3                # the coarse crop's cell in fine cells: 15 x 0.75 m = 11.25 m
network:
  planes: 8               # value planes (VIN's abstract actions)
  iterations: 10          # value iteration steps at each scale: 2.5 m fine, 7.5 m coarse
dagger:
  rounds: 3               # student roll-outs after the expert's round 0
  episodes: 600           # roll-outs per round, category-balanced train starts
  max_steps: 30           # the evaluation's T
fit:
  epochs: 4               # passes over all the data after each round
  batch: 64
  optimizer: {method: adam, learning_rate: 0.003, beta1: 0.9, beta2: 0.999, epsilon: 1.0e-8, max_gradient_norm: 5}
a2c:                      # CSASR's A2C settings (configs/planner.yaml), on CSASR's reward
  envs: 16
  rollout: 20             # k-step returns
  gamma: 0.95
  entropy: 0.01           # alpha
  value: 0.5              # beta
  env_steps: 600000
  value_warmup_updates: 25  # updates that fit the critic's output only (the imitation never trained it)
  checkpoint_every: 50
  optimizer: {method: adam, learning_rate: 0.00025, beta1: 0.9, beta2: 0.999, epsilon: 1.0e-8, max_gradient_norm: 0.5}
