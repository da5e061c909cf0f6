#include "src/plan/cmp_network.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace aos::plan {

ValueIterationShape CmpNetworkShape::coarse() const {
  ValueIterationShape s;
  s.channels = channels, s.size = coarse_size, s.planes = planes, s.iterations = iterations;
  s.actions = 0, s.extras = 0, s.goals = goals;
  return s;
}

ValueIterationShape CmpNetworkShape::fine() const {
  ValueIterationShape s;
  s.channels = channels + 1, s.size = fine_size, s.planes = planes, s.iterations = iterations;
  s.actions = actions + 1, s.extras = extras, s.goals = goals;  // the logits, then the value
  return s;
}

template <class T>
CmpNetwork<T>::CmpNetwork(const CmpNetworkShape& shape)
    : shape_(shape), coarse_(shape.coarse()), fine_(shape.fine()) {
  if (shape.scale < 1) throw std::invalid_argument("CmpNetwork: scale >= 1");
  const int Sf = shape.fine_size, Sc = shape.coarse_size, n = Sf * Sf;
  up_index_.resize(4 * static_cast<size_t>(n));
  up_weight_.resize(4 * static_cast<size_t>(n));
  // Fine cell (r, c) lies (r - Sf/2, c - Sf/2) fine cells from the agent, which is the
  // centre of both crops: at (Sc/2 + (r - Sf/2) / scale, ...) in coarse cells.
  for (int r = 0; r < Sf; ++r) {
    for (int c = 0; c < Sf; ++c) {
      const double y = std::clamp(Sc / 2 + static_cast<double>(r - Sf / 2) / shape.scale, 0.0, Sc - 1.0);
      const double x = std::clamp(Sc / 2 + static_cast<double>(c - Sf / 2) / shape.scale, 0.0, Sc - 1.0);
      const int y0 = std::min(static_cast<int>(std::floor(y)), Sc - 2), x0 = std::min(static_cast<int>(std::floor(x)), Sc - 2);
      const double fy = y - y0, fx = x - x0;
      const size_t k = 4 * static_cast<size_t>(r * Sf + c);
      up_index_[k + 0] = y0 * Sc + x0, up_weight_[k + 0] = static_cast<T>((1 - fy) * (1 - fx));
      up_index_[k + 1] = y0 * Sc + x0 + 1, up_weight_[k + 1] = static_cast<T>((1 - fy) * fx);
      up_index_[k + 2] = (y0 + 1) * Sc + x0, up_weight_[k + 2] = static_cast<T>(fy * (1 - fx));
      up_index_[k + 3] = (y0 + 1) * Sc + x0 + 1, up_weight_[k + 3] = static_cast<T>(fy * fx);
    }
  }
  fine_in_.resize((shape.channels + 1) * n);
  dfine_in_.resize((shape.channels + 1) * n);
  dcoarse_values_.resize(Sc * Sc);
}

template <class T>
const typename CmpNetwork<T>::Vector& CmpNetwork<T>::forward(const T* p, const T* fine_map, const T* coarse_map,
                                                             const T* extra, int goal) {
  const int n = fine_cells(), C = shape_.channels;
  coarse_.forward(p, coarse_map, nullptr, goal);
  const Vector& Vc = coarse_.values();
  std::copy(fine_map, fine_map + C * n, fine_in_.data());
  T* up = fine_in_.data() + C * n;
  for (int i = 0; i < n; ++i) {
    const size_t k = 4 * static_cast<size_t>(i);
    up[i] = up_weight_[k] * Vc[up_index_[k]] + up_weight_[k + 1] * Vc[up_index_[k + 1]] +
            up_weight_[k + 2] * Vc[up_index_[k + 2]] + up_weight_[k + 3] * Vc[up_index_[k + 3]];
  }
  return fine_.forward(p + shape_.coarse().parameter_count(), fine_in_.data(), extra, goal);
}

template <class T>
void CmpNetwork<T>::backward(const T* p, const T* doutputs, T* grad) {
  const int n = fine_cells(), C = shape_.channels, offset = shape_.coarse().parameter_count();
  fine_.backward(p + offset, doutputs, grad + offset, dfine_in_.data());
  const T* dup = dfine_in_.data() + C * n;
  dcoarse_values_.setZero();
  for (int i = 0; i < n; ++i) {
    const size_t k = 4 * static_cast<size_t>(i);
    for (size_t m = 0; m < 4; ++m) dcoarse_values_[up_index_[k + m]] += up_weight_[k + m] * dup[i];
  }
  coarse_.backward(p, nullptr, grad, nullptr, dcoarse_values_.data());
}

template class CmpNetwork<float>;
template class CmpNetwork<double>;

}  // namespace aos::plan
