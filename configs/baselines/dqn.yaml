# aos_train_baseline --method dqn (docs/baselines.md, "dqn"): the DQN baseline [4],
# Caicedo & Lazebnik's active localisation by Q-learning, on the agent's eight actions.
# State: the planner's observation features of the last 3 frames and the target's one-hot;
# Q-network: one hidden layer of 256 ReLU units. Reward: +1 / -1 / 0 as the learned
# detector's box gets better / worse / stays (IoU with the truth), +3 when it passes IoU
# 0.25 (the episode ends, as in CSASR's training), -3 at 30 actions without it.
# Budget: CSASR's 600,000 env steps.
method: dqn
seed: 20150501
network:
  stack: 3                # frames of features in the state
  hidden: 256
reward:
  success: 3              # their trigger reward eta
  timeout: -3
  timeout_at: 30          # the evaluation's T
dqn:
  envs: 16
  steps_per_iteration: 4  # env steps of every environment between learning phases
  env_steps: 600000
  replay: 50000           # transitions kept
  warmup: 5000            # transitions before the first update
  updates_per_iteration: 4  # minibatch updates per 64 new transitions
  batch: 64
  gamma: 0.9              # theirs
  epsilon_start: 1.0      # epsilon-greedy, falling linearly...
  epsilon_end: 0.1
  epsilon_decay: 0.5      # ...over the first half of the budget
  target_every: 1000      # updates between copies to the target network
  test_epsilon: 0.05      # the DQN evaluation protocol
  checkpoint_every: 50000
  optimizer: {method: adam, learning_rate: 0.00025, beta1: 0.9, beta2: 0.999, epsilon: 1.0e-8, max_gradient_norm: 10}
