# aos_train_baseline --method dnn-rl (docs/baselines.md, "dnn-rl"): the DNN-RL baseline [2],
# next-best-view selection by RL on the detector's confidence. Labels: walks on train rooms,
# every state's eight actions looked ahead (rendered, run through the learned detector):
# the gain in the detector's confidence of the target, and the state each action leads to;
# the walk takes the best-labelled action half of the time.
# Fit: fitted Q iteration: the scorer (observation features + target one-hot -> 256 ReLU -> 8)
# regresses gain + gamma * max Q(next state) (no bootstrap where the search stops) by mean
# squared error. At test time the agent takes the best-scored action, and a random one with
# probability test_epsilon (the loop breaker).
# Budget (docs/baselines.md, "The protocol"): 600,000 env steps = 66,667 labelled states
# at 9 renders and detector analyses each (the step and its eight look-aheads).
method: dnn-rl
seed: 20170529
network:
  hidden: 256
labels:
  episodes: 6850          # walks (about 9.7 states each: 66.7k states)
  steps: 16               # states per walk (fewer when the search ends first)
  greedy_fraction: 0.5    # the walk takes the best-labelled action this often, else a random one
  refused_gain: -0.05     # the label of a refused move or look
  stop_confidence: 0.25   # a look-ahead above it ends the search (Algorithm 1's stop): no bootstrap
test_epsilon: 0.05        # the loop breaker (the DQN evaluation protocol's epsilon)
fit:
  gamma: 0.8              # chosen on val among 0, 0.5, 0.8, 0.95 (docs/baselines.md)
  iterations: 10          # fitted Q iterations: returns reach 10 steps ahead
  epochs: 4               # passes over the states per iteration (40 in all)
  batch: 64
  optimizer: {method: adam, learning_rate: 0.001, beta1: 0.9, beta2: 0.999, epsilon: 1.0e-8, max_gradient_norm: 1.0}
