#include "src/plan/conv_encoder.h"

#include <algorithm>
#include <cmath>

#include "src/common/error.h"
#include "src/common/random.h"

namespace aos::plan {

std::array<nn::ConvShape, 3> cnn_layer_shapes(int channels) {
  AOS_DEMAND(channels > 0);
  std::array<nn::ConvShape, 3> s;
  s[0] = {channels, kCnnImageSize, kCnnImageSize, 32, 8, 4, 0};
  s[1] = {32, s[0].out_height(), s[0].out_width(), 64, 4, 2, 0};
  s[2] = {64, s[1].out_height(), s[1].out_width(), 32, 3, 1, 0};
  return s;
}

int cnn_parameter_count(int channels) {
  int n = 0;
  for (const nn::ConvShape& s : cnn_layer_shapes(channels)) n += s.out_channels * s.patch_size() + s.out_channels;
  return n;
}

long long cnn_multiply_adds(int channels) {
  long long n = 0;
  for (const nn::ConvShape& s : cnn_layer_shapes(channels)) n += s.multiply_adds();
  return n;
}

template <typename T>
ConvEncoder<T>::ConvEncoder(int channels, int batch, int max_steps, int offset) : batch_(batch) {
  AOS_DEMAND(batch > 0 && max_steps > 0);
  const std::array<nn::ConvShape, 3> shapes = cnn_layer_shapes(channels);
  AOS_DEMAND(shapes[2].output_size() == kCnnOutputSize);
  size_t scratch = 0;
  for (int l = 0; l < 3; ++l) {
    conv[l] = {shapes[l], offset};
    offset += conv[l].parameter_count();
    const nn::ConvShape& s = shapes[l];
    scratch = std::max(scratch, static_cast<size_t>(s.patch_size()) * s.out_height() * s.out_width() * batch);
  }
  cols_.resize(scratch);
  dcols_.resize(scratch);
  steps_.resize(static_cast<size_t>(max_steps));
  for (Step& st : steps_) {
    st.a1.resize(shapes[0].output_size(), batch);
    st.a2.resize(shapes[1].output_size(), batch);
    st.out.resize(shapes[2].output_size(), batch);
  }
  da1_.resize(shapes[0].output_size(), batch);
  da2_.resize(shapes[1].output_size(), batch);
}

template <typename T>
int ConvEncoder<T>::parameter_count() const {
  return conv[0].parameter_count() + conv[1].parameter_count() + conv[2].parameter_count();
}

template <typename T>
void ConvEncoder<T>::initialise(T* params, std::uint64_t seed) const {
  Random rng(mix_seed(seed, 0xC11));
  for (const nn::Conv2d<T>& l : conv) {
    const double scale = std::sqrt(6.0 / l.shape.patch_size());
    T* w = params + l.offset;
    const int n = l.shape.out_channels * l.shape.patch_size();
    for (int i = 0; i < n; ++i) w[i] = static_cast<T>(rng.uniform(-scale, scale));
    std::fill_n(w + n, l.shape.out_channels, T(0));
  }
}

template <typename T>
const typename ConvEncoder<T>::Matrix& ConvEncoder<T>::forward(const T* p, int s, const T* x) {
  AOS_DEMAND(s >= 0 && s < static_cast<int>(steps_.size()));
  Step& st = steps_[static_cast<size_t>(s)];
  conv[0].forward(p, x, batch_, cols_.data(), st.a1.data());
  nn::relu_in_place<T>(st.a1);
  conv[1].forward(p, st.a1.data(), batch_, cols_.data(), st.a2.data());
  nn::relu_in_place<T>(st.a2);
  conv[2].forward(p, st.a2.data(), batch_, cols_.data(), st.out.data());
  return st.out;
}

template <typename T>
void ConvEncoder<T>::backward(const T* p, T* g, int s, const T* x, const Matrix& doutput) {
  AOS_DEMAND(s >= 0 && s < static_cast<int>(steps_.size()) && doutput.rows() == kCnnOutputSize &&
             doutput.cols() == batch_);
  const Step& st = steps_[static_cast<size_t>(s)];
  conv[2].backward(p, g, st.a2.data(), batch_, doutput.data(), cols_.data(), dcols_.data(), da2_.data());
  nn::relu_backward_in_place<T>(st.a2, da2_);
  conv[1].backward(p, g, st.a1.data(), batch_, da2_.data(), cols_.data(), dcols_.data(), da1_.data());
  nn::relu_backward_in_place<T>(st.a1, da1_);
  conv[0].backward(p, g, x, batch_, da1_.data(), cols_.data(), dcols_.data(), nullptr);
}

template class ConvEncoder<float>;
template class ConvEncoder<double>;

}  // namespace aos::plan
