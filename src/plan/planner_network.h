#pragma once
// The cross-modal action planner's network (paper Fig. 3; docs/planner.md, "Network"):
//
//   observation features --FC + ReLU--> visual (512)
//     or, with image_channels > 0: the 64 x 64 image --ConvEncoder (SimpleCNN)--> 512
//     --the same FC + ReLU--> visual (512)
//   target index --Embedding + ReLU--> word (512)
//     or, with target_images (TD-RL, docs/baselines.md): target index --> that target
//     image's features (a frozen table) --the same FC + ReLU (siamese)--> word (= visual);
//     with image_channels too, the table holds images, through the same CNN and FC
//   [visual; word] --LSTM--> h (hidden)
//   time step --Embedding + ReLU--> time (32)
//   [h; time] --Linear--> policy logits (8 actions, 9 with the stop action)
//   [h; time] --Linear--> value
//
// One object runs a segment of up to `max_steps` time steps over `batch` columns (one per
// environment or sequence) and keeps what backpropagation through time needs. Caches are
// allocated once by the constructor; forward and backward allocate nothing. The
// parameters are an external flat array (see parameter_count and the layers' offsets).

#include <cstdint>
#include <vector>

#include <memory>

#include "src/plan/conv_encoder.h"
#include "src/plan/nn_layers.h"

namespace aos::plan {

struct NetworkShape {
  int features = 0;     ///< The encoder's output size.
  int visual = 512;     ///< FC after the visual features (the paper's 512).
  int word = 512;       ///< Target embedding (the paper's 512).
  int targets = 6;      ///< Target vocabulary.
  int hidden = 256;     ///< LSTM state (the paper does not give it).
  int time = 32;        ///< Time-step embedding (the paper's 32).
  int max_steps = 100;  ///< Time vocabulary: steps 0..max_steps-1 (T_max).
  int actions = 8;      ///< 9 with the stop action (NC-CSASR).
  /// TD-RL: `targets` indexes target images, whose observation features (features floats
  /// each) form the word table; they pass through visual_fc, shared with the observation,
  /// and receive no gradient (the table is an input stored with the parameters). word must
  /// equal visual. With image_channels > 0 the table holds the images themselves, and they
  /// pass through the observation's CNN as well (siamese: the same weights, whose gradient
  /// sums both branches).
  bool target_images = false;
  /// > 0: the observation is a kCnnImageSize^2 image of this many channels (HWC, in
  /// [0, 1]; features = channels * 64 * 64) read by the CNN encoder, whose 512 outputs
  /// feed visual_fc. 0: visual_fc reads the fixed features.
  int image_channels = 0;

  /// What visual_fc reads: the CNN's output or the features.
  int visual_input() const { return image_channels > 0 ? kCnnOutputSize : features; }

  bool operator==(const NetworkShape&) const = default;
};

/// The number of parameters of a network of this shape (the layers' sum, in the order
/// the constructor lays them out).
inline int planner_parameter_count(const NetworkShape& s) {
  return (s.image_channels > 0 ? cnn_parameter_count(s.image_channels) : 0) +
         (s.visual_input() * s.visual + s.visual) + s.targets * (s.target_images ? s.features : s.word) +
         4 * s.hidden * (s.visual + s.word + s.hidden + 1) +
         s.max_steps * s.time + (s.hidden + s.time + 1) * s.actions + (s.hidden + s.time + 1);
}

template <typename T>
class PlannerNetwork {
 public:
  using Matrix = nn::Matrix<T>;

  PlannerNetwork(const NetworkShape& shape, int batch, int max_steps);

  const NetworkShape& shape() const { return shape_; }
  int batch() const { return batch_; }
  int max_steps() const { return max_segment_; }
  int parameter_count() const { return parameter_count_; }

  /// Writes initial parameters (Glorot-uniform linear layers, small policy head, forget
  /// bias 1) for `seed`; the same seed gives the same values.
  void initialise(T* params, std::uint64_t seed) const;

  /// Starts a segment from the recurrent state (h, c), each hidden x batch.
  void begin_segment(const nn::In<T>& h0, const nn::In<T>& c0);
  /// Starts a segment from zero state.
  void begin_segment_zero();

  /// Step s (0, 1, ... in order) of the segment. features: F x batch; target, time: one
  /// index per column; reset[j] != 0 starts a new episode in column j (its state is
  /// zeroed). Returns the logits (actions x batch) and the values (1 x batch), valid until
  /// the next segment.
  void forward_step(const T* params, int s, const nn::In<T>& features, const int* target, const int* time,
                    const std::uint8_t* reset);
  const Matrix& logits(int s) const { return steps_[s].logits; }
  const Matrix& values(int s) const { return steps_[s].value; }
  /// The recurrent state after step s.
  const Matrix& h(int s) const { return steps_[s].lstm.h; }
  const Matrix& c(int s) const { return steps_[s].lstm.c; }

  /// Backpropagation through steps [0, steps) of the segment: dlogits[s] (actions x batch)
  /// and dvalues[s] (1 x batch) are the loss gradients of step s's outputs. Parameter
  /// gradients are added to `grads` (none to a target-image table). No gradient flows into
  /// the segment's initial state.
  void backward(const T* params, T* grads, int steps, const std::vector<Matrix>& dlogits,
                const std::vector<Matrix>& dvalues);

  // Layers (public for the per-layer tests and the model file's documentation).
  /// With image_channels > 0 (its parameters come first), else null.
  std::unique_ptr<ConvEncoder<T>> cnn;
  /// With image_channels > 0 and target_images: the same CNN (the same parameters) over the
  /// target images, with its own activations for backpropagation; else null.
  std::unique_ptr<ConvEncoder<T>> target_cnn;
  nn::Linear<T> visual_fc;
  nn::Embedding<T> word_embedding;  ///< With target_images: the frozen table of image features.
  nn::Lstm<T> lstm;
  nn::Embedding<T> time_embedding;
  nn::Linear<T> policy_head;
  nn::Linear<T> value_head;

 private:
  struct Step {
    nn::LstmCache<T> lstm;   // lstm.x = [visual; word], both after ReLU
    Matrix features;         // F x B
    Matrix target_features;  // F x B, the target images' (target_images only)
    Matrix time;             // time x B, after ReLU
    Matrix z;                // [h; time]
    Matrix logits, value;
    std::vector<int> target, time_index;
    std::vector<std::uint8_t> reset;
  };
  NetworkShape shape_;
  int batch_ = 0, max_segment_ = 0, parameter_count_ = 0;
  Matrix h0_, c0_;
  std::vector<Step> steps_;
  // Backward scratch.
  nn::LstmScratch<T> lstm_scratch_;
  Matrix dz_, dz_value_, dh_, dc_, dh_prev_, dc_prev_, dx_, dtime_, dcnn_;
};

extern template class PlannerNetwork<float>;
extern template class PlannerNetwork<double>;

}  // namespace aos::plan
