#pragma once
// The planner's learned visual encoder (docs/planner.md, "The CNN encoder"): habitat-
// baselines' SimpleCNN over the camera image downsampled to 64 x 64,
//
//   image (C x 64 x 64; C = 3 RGB, 4 RGB-D) --conv 8x8 /4, 32, ReLU--> 32 x 15 x 15
//     --conv 4x4 /2, 64, ReLU--> 64 x 6 x 6 --conv 3x3 /1, 32--> 32 x 4 x 4 = 512 floats
//
// (no ReLU after the last convolution, as SimpleCNN), which the planner network's visual
// FC (512 -> 512, ReLU) then reads in place of the fixed features. One object runs a
// segment of up to `max_steps` time steps over `batch` columns and keeps each step's
// activations for backpropagation through time; everything is allocated by the
// constructor.

#include <array>
#include <cstdint>
#include <vector>

#include "src/plan/conv_layer.h"

namespace aos::plan {

inline constexpr int kCnnImageSize = 64;  ///< The encoder's input is 64 x 64 pixels.

/// The three convolutions for `channels` input channels.
std::array<nn::ConvShape, 3> cnn_layer_shapes(int channels);
/// Parameters of the three convolutions.
int cnn_parameter_count(int channels);
/// Floats out of the encoder (32 x 4 x 4).
inline constexpr int kCnnOutputSize = 512;
/// Multiply-adds of one image's forward pass.
long long cnn_multiply_adds(int channels);

template <typename T>
class ConvEncoder {
 public:
  using Matrix = nn::Matrix<T>;

  ConvEncoder(int channels, int batch, int max_steps, int offset);

  int parameter_count() const;
  int input_size() const { return conv[0].shape.input_size(); }
  int batch() const { return batch_; }

  /// He-uniform weights (fan-in), zero biases, from `seed`.
  void initialise(T* params, std::uint64_t seed) const;

  /// Step s: x is input_size x batch (contiguous, the caller keeps it for backward).
  /// Returns the output, kCnnOutputSize x batch, valid until step s is run again.
  const Matrix& forward(const T* p, int s, const T* x);
  /// Step s's output, as forward last returned it.
  const Matrix& output(int s) const { return steps_[static_cast<size_t>(s)].out; }
  /// Step s's backward pass from the gradient reaching its output (kCnnOutputSize x
  /// batch); parameter gradients are added to g. No gradient flows into the image.
  void backward(const T* p, T* g, int s, const T* x, const Matrix& doutput);

  std::array<nn::Conv2d<T>, 3> conv;

 private:
  struct Step {
    Matrix a1, a2, out;  // after conv1 + ReLU, conv2 + ReLU, conv3
  };
  int batch_ = 0;
  std::vector<Step> steps_;
  std::vector<T> cols_, dcols_;  // the largest layer's, shared by the three
  Matrix da1_, da2_;
};

extern template class ConvEncoder<float>;
extern template class ConvEncoder<double>;

}  // namespace aos::plan
