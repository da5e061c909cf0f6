#include "src/plan/planner_network.h"

#include <algorithm>
#include <cmath>

#include "src/common/error.h"
#include "src/common/random.h"

namespace aos::plan {

template <typename T>
PlannerNetwork<T>::PlannerNetwork(const NetworkShape& shape, int batch, int max_steps)
    : shape_(shape), batch_(batch), max_segment_(max_steps) {
  AOS_DEMAND(shape.features > 0 && shape.visual > 0 && shape.word > 0 && shape.targets > 0 && shape.hidden > 0 &&
             shape.time > 0 && shape.max_steps > 0 && shape.actions > 1 && batch > 0 && max_steps > 0);
  AOS_DEMAND(!shape.target_images || shape.word == shape.visual);
  AOS_DEMAND(shape.image_channels >= 0);
  int offset = 0;
  if (shape.image_channels > 0) {
    cnn = std::make_unique<ConvEncoder<T>>(shape.image_channels, batch, max_steps, offset);
    AOS_DEMAND(shape.features == cnn->input_size());
    if (shape.target_images) target_cnn = std::make_unique<ConvEncoder<T>>(shape.image_channels, batch, max_steps, offset);
    offset += cnn->parameter_count();
  }
  visual_fc = {shape.visual_input(), shape.visual, offset};
  offset += visual_fc.parameter_count();
  word_embedding = {shape.targets, shape.target_images ? shape.features : shape.word, offset};
  offset += word_embedding.parameter_count();
  lstm = {shape.visual + shape.word, shape.hidden, offset};
  offset += lstm.parameter_count();
  time_embedding = {shape.max_steps, shape.time, offset};
  offset += time_embedding.parameter_count();
  policy_head = {shape.hidden + shape.time, shape.actions, offset};
  offset += policy_head.parameter_count();
  value_head = {shape.hidden + shape.time, 1, offset};
  offset += value_head.parameter_count();
  parameter_count_ = offset;
  AOS_DEMAND(parameter_count_ == planner_parameter_count(shape));

  const int H = shape.hidden, B = batch, X = shape.visual + shape.word;
  h0_ = Matrix::Zero(H, B);
  c0_ = Matrix::Zero(H, B);
  steps_.resize(static_cast<size_t>(max_steps));
  for (Step& s : steps_) {
    s.lstm.resize(X, H, B);
    s.features.resize(shape.features, B);
    if (shape.target_images) s.target_features.resize(shape.features, B);
    s.time.resize(shape.time, B);
    s.z.resize(H + shape.time, B);
    s.logits.resize(shape.actions, B);
    s.value.resize(1, B);
    s.target.resize(static_cast<size_t>(B));
    s.time_index.resize(static_cast<size_t>(B));
    s.reset.resize(static_cast<size_t>(B));
  }
  lstm_scratch_.resize(H, B);
  dz_.resize(H + shape.time, B);
  dz_value_.resize(H + shape.time, B);
  dh_.resize(H, B), dc_.resize(H, B), dh_prev_.resize(H, B), dc_prev_.resize(H, B);
  dx_.resize(X, B);
  dtime_.resize(shape.time, B);
  if (cnn) dcnn_.resize(kCnnOutputSize, B);
}

template <typename T>
void PlannerNetwork<T>::initialise(T* params, std::uint64_t seed) const {
  Random rng(mix_seed(seed, 0x9E7));
  auto uniform = [&](T* p, int n, double scale) {
    for (int i = 0; i < n; ++i) p[i] = static_cast<T>(rng.uniform(-scale, scale));
  };
  auto linear = [&](const nn::Linear<T>& l, double gain) {
    uniform(params + l.offset, l.out * l.in, gain * std::sqrt(6.0 / (l.in + l.out)));
    for (int i = 0; i < l.out; ++i) params[l.offset + l.out * l.in + i] = T(0);
  };
  linear(visual_fc, 1.0);
  // Embeddings: positive-leaning so that few units start dead behind the ReLU.
  for (const nn::Embedding<T>* e : {&word_embedding, &time_embedding}) {
    T* p = params + e->offset;
    for (int i = 0; i < e->parameter_count(); ++i) p[i] = static_cast<T>(rng.uniform(-0.5, 1.0));
  }
  // A target-image table is the images' features, written by whoever has the images.
  if (shape_.target_images) std::fill_n(params + word_embedding.offset, word_embedding.parameter_count(), T(0));
  const int H = lstm.hidden;
  uniform(params + lstm.offset, 4 * H * (lstm.in + H), 1.0 / std::sqrt(static_cast<double>(H)));
  T* bias = params + lstm.offset + 4 * H * (lstm.in + H);
  for (int i = 0; i < 4 * H; ++i) bias[i] = (i >= H && i < 2 * H) ? T(1) : T(0);  // forget gate
  linear(policy_head, 0.01);  // a near-uniform initial policy
  linear(value_head, 1.0);
  // Its own stream, so that the fixed-feature networks' draws are unchanged.
  if (cnn) cnn->initialise(params, seed);
}

template <typename T>
void PlannerNetwork<T>::begin_segment(const nn::In<T>& h0, const nn::In<T>& c0) {
  AOS_DEMAND(h0.rows() == shape_.hidden && h0.cols() == batch_ && c0.rows() == shape_.hidden && c0.cols() == batch_);
  h0_ = h0;
  c0_ = c0;
}

template <typename T>
void PlannerNetwork<T>::begin_segment_zero() {
  h0_.setZero();
  c0_.setZero();
}

template <typename T>
void PlannerNetwork<T>::forward_step(const T* p, int s, const nn::In<T>& features, const int* target, const int* time,
                                     const std::uint8_t* reset) {
  AOS_DEMAND(s >= 0 && s < max_segment_ && features.rows() == shape_.features && features.cols() == batch_);
  Step& st = steps_[s];
  const int V = shape_.visual, H = shape_.hidden;
  st.features = features;
  for (int j = 0; j < batch_; ++j) {
    AOS_DEMAND(target[j] >= 0 && target[j] < shape_.targets && time[j] >= 0 && time[j] < shape_.max_steps);
    st.target[j] = target[j], st.time_index[j] = time[j], st.reset[j] = reset[j];
  }
  if (cnn) {
    visual_fc.forward(p, cnn->forward(p, s, st.features.data()), st.lstm.x.topRows(V));
  } else {
    visual_fc.forward(p, st.features, st.lstm.x.topRows(V));
  }
  nn::relu_in_place<T>(st.lstm.x.topRows(V));
  if (shape_.target_images) {
    // The target image's features through the observation's own FC (siamese).
    word_embedding.forward(p, st.target.data(), st.target_features);
    if (target_cnn) {
      visual_fc.forward(p, target_cnn->forward(p, s, st.target_features.data()), st.lstm.x.bottomRows(V));
    } else {
      visual_fc.forward(p, st.target_features, st.lstm.x.bottomRows(V));
    }
  } else {
    word_embedding.forward(p, st.target.data(), st.lstm.x.bottomRows(shape_.word));
  }
  nn::relu_in_place<T>(st.lstm.x.bottomRows(shape_.word));
  const Matrix& h_prev = s == 0 ? h0_ : steps_[s - 1].lstm.h;
  const Matrix& c_prev = s == 0 ? c0_ : steps_[s - 1].lstm.c;
  for (int j = 0; j < batch_; ++j) {
    if (reset[j]) {
      st.lstm.h_prev.col(j).setZero();
      st.lstm.c_prev.col(j).setZero();
    } else {
      st.lstm.h_prev.col(j) = h_prev.col(j);
      st.lstm.c_prev.col(j) = c_prev.col(j);
    }
  }
  lstm.forward(p, st.lstm);
  time_embedding.forward(p, st.time_index.data(), st.time);
  nn::relu_in_place<T>(st.time);
  st.z.topRows(H) = st.lstm.h;
  st.z.bottomRows(shape_.time) = st.time;
  policy_head.forward(p, st.z, st.logits);
  value_head.forward(p, st.z, st.value);
}

template <typename T>
void PlannerNetwork<T>::backward(const T* p, T* g, int steps, const std::vector<Matrix>& dlogits,
                                 const std::vector<Matrix>& dvalues) {
  AOS_DEMAND(steps >= 1 && steps <= max_segment_ && static_cast<int>(dlogits.size()) >= steps &&
             static_cast<int>(dvalues.size()) >= steps);
  const int V = shape_.visual, H = shape_.hidden;
  dh_.setZero();  // gradient reaching h_s from step s + 1
  dc_.setZero();
  for (int s = steps - 1; s >= 0; --s) {
    Step& st = steps_[s];
    // Heads: z = [h; time].
    nn::Out<T> dz(dz_);
    policy_head.backward(p, g, st.z, dlogits[s], &dz);
    nn::Out<T> dz_value(dz_value_);
    value_head.backward(p, g, st.z, dvalues[s], &dz_value);
    dz_ += dz_value_;
    dh_ += dz_.topRows(H);
    dtime_ = dz_.bottomRows(shape_.time);
    nn::relu_backward_in_place<T>(st.time, dtime_);
    time_embedding.backward(g, st.time_index.data(), dtime_);
    // LSTM.
    lstm.backward(p, g, st.lstm, dh_, dc_, lstm_scratch_, dx_, dh_prev_, dc_prev_);
    // Inputs: [visual; word], behind their ReLUs.
    auto dvisual = dx_.topRows(V);
    nn::Out<T> dvisual_ref(dvisual);
    nn::relu_backward_in_place<T>(st.lstm.x.topRows(V), dvisual_ref);
    if (cnn) {
      nn::Out<T> dcnn(dcnn_);
      // forward() of step s left its output in the encoder's step-s cache.
      visual_fc.backward(p, g, cnn->output(s), dvisual, &dcnn);
      cnn->backward(p, g, s, st.features.data(), dcnn_);
    } else {
      visual_fc.backward(p, g, st.features, dvisual, nullptr);
    }
    auto dword = dx_.bottomRows(shape_.word);
    nn::Out<T> dword_ref(dword);
    nn::relu_backward_in_place<T>(st.lstm.x.bottomRows(shape_.word), dword_ref);
    if (target_cnn) {
      nn::Out<T> dcnn(dcnn_);
      visual_fc.backward(p, g, target_cnn->output(s), dword, &dcnn);
      target_cnn->backward(p, g, s, st.target_features.data(), dcnn_);
    } else if (shape_.target_images) {
      visual_fc.backward(p, g, st.target_features, dword, nullptr);
    } else {
      word_embedding.backward(g, st.target.data(), dword);
    }
    // Into step s - 1, except across an episode start.
    for (int j = 0; j < batch_; ++j) {
      if (st.reset[j]) {
        dh_.col(j).setZero();
        dc_.col(j).setZero();
      } else {
        dh_.col(j) = dh_prev_.col(j);
        dc_.col(j) = dc_prev_.col(j);
      }
    }
  }
}

template class PlannerNetwork<float>;
template class PlannerNetwork<double>;

}  // namespace aos::plan
