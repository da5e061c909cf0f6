# aos_train_baseline --method dnn-rl (docs/baselines.md, "dnn-rl"): the DNN-RL baseline [2],
# next-best-view selection. Labels: walks on train rooms, every state's eight actions looked
# ahead (rendered, run through the learned detector): label = the gain in the detector's
# confidence of the target; the walk takes the best-labelled action half of the time.
# Fit: the scorer (observation features + target one-hot -> 256 ReLU -> 8) regresses the
# labels by mean squared error. At test time the agent takes the best-scored action.
method: dnn-rl
seed: 20170529
network:
  hidden: 256
labels:
  episodes: 2000          # walks
  steps: 16               # states per walk (fewer when the search ends first)
  greedy_fraction: 0.5    # the walk takes the best-labelled action this often, else a random one
  refused_gain: -0.05     # the label of a refused move or look
fit:
  epochs: 30
  batch: 64
  optimizer: {method: adam, learning_rate: 0.001, beta1: 0.9, beta2: 0.999, epsilon: 1.0e-8, max_gradient_norm: 1.0}
