# aos_train_baseline --method cmp (docs/baselines.md, "CMP"): the CMP baseline [18] on AOS.
# An egocentric top-down map from depth and egomotion (with the learned detector's target
# reports), a value iteration network over it, imitation of the A* expert with DAgger.
method: cmp
seed: 20170428
map:
  cell_m: 0.25            # one cell per move (the lattice's step)
  size: 15                # cells along the crop's side: 3.75 m, the agent in the centre
network:
  planes: 8               # value planes (VIN's abstract actions)
  iterations: 10          # value iteration steps: plans reach 10 cells (2.5 m)
dagger:
  rounds: 3               # student roll-outs after the expert's round 0
  episodes: 600           # roll-outs per round, category-balanced train starts
  max_steps: 30           # the evaluation's T
fit:
  epochs: 4               # passes over all the data after each round
  batch: 64
  optimizer: {method: adam, learning_rate: 0.003, beta1: 0.9, beta2: 0.999, epsilon: 1.0e-8, max_gradient_norm: 5}
