#pragma once
// A 2-D convolution as im2col + one GEMM (docs/planner.md, "The CNN encoder"), with its
// exact backward pass (backward-weights by GEMM, backward-data by GEMM + col2im).
//
// Layout: a batch of images is a matrix with one column per image, each column the image
// in HWC order (channel fastest: element (c, x, y) at c + C * (x + W * y)). Then the
// GEMM's output, out_channels x (Ho * Wo * B) column-major, is already the next layer's
// HWC batch, and im2col copies runs of C contiguous floats.
//
// im2col: row r = c + C * (kx + k * ky) of column ox + Wo * (oy + Ho * b) holds input
// (c, ox * stride - padding + kx, oy * stride - padding + ky) of image b (0 outside).
//
// Conventions as nn_layers.h: parameters in a flat array at `offset` (W out x (k k C)
// column-major, then b); backward accumulates parameter gradients and overwrites input
// gradients; callers own every buffer, and nothing here allocates.

#include <algorithm>
#include <cstddef>

#include <Eigen/Core>

#include "src/plan/nn_layers.h"

namespace aos::plan::nn {

struct ConvShape {
  int in_channels = 0, height = 0, width = 0;
  int out_channels = 0, kernel = 1, stride = 1, padding = 0;

  int out_height() const { return (height + 2 * padding - kernel) / stride + 1; }
  int out_width() const { return (width + 2 * padding - kernel) / stride + 1; }
  int input_size() const { return in_channels * height * width; }    ///< Floats per image in.
  int output_size() const { return out_channels * out_height() * out_width(); }
  int patch_size() const { return kernel * kernel * in_channels; }  ///< im2col rows.
  /// Multiply-adds of one image's forward pass.
  long long multiply_adds() const {
    return static_cast<long long>(out_channels) * patch_size() * out_height() * out_width();
  }
  bool valid() const {
    return in_channels > 0 && height > 0 && width > 0 && out_channels > 0 && kernel > 0 && stride > 0 &&
           padding >= 0 && height + 2 * padding >= kernel && width + 2 * padding >= kernel;
  }
};

template <typename T>
struct Conv2d {
  ConvShape shape;
  int offset = 0;

  int parameter_count() const { return shape.out_channels * shape.patch_size() + shape.out_channels; }
  Eigen::Map<const Matrix<T>> W(const T* p) const { return {p + offset, shape.out_channels, shape.patch_size()}; }
  Eigen::Map<const Eigen::Matrix<T, Eigen::Dynamic, 1>> b(const T* p) const {
    return {p + offset + shape.out_channels * shape.patch_size(), shape.out_channels};
  }

  /// cols (patch_size x Ho Wo B) from x (input_size x B), both contiguous.
  void im2col(const T* x, int batch, T* cols) const {
    const ConvShape& s = shape;
    const int C = s.in_channels, k = s.kernel, Ho = s.out_height(), Wo = s.out_width();
    const std::ptrdiff_t patch = s.patch_size(), image = s.input_size();
    for (int bi = 0; bi < batch; ++bi) {
      const T* xb = x + bi * image;
      for (int oy = 0; oy < Ho; ++oy) {
        for (int ox = 0; ox < Wo; ++ox) {
          T* col = cols + (ox + static_cast<std::ptrdiff_t>(Wo) * (oy + static_cast<std::ptrdiff_t>(Ho) * bi)) * patch;
          for (int ky = 0; ky < k; ++ky) {
            const int iy = oy * s.stride - s.padding + ky;
            T* row = col + static_cast<std::ptrdiff_t>(ky) * k * C;
            if (iy < 0 || iy >= s.height) {
              std::fill_n(row, k * C, T(0));
              continue;
            }
            const int ix0 = ox * s.stride - s.padding;
            if (ix0 >= 0 && ix0 + k <= s.width) {  // the whole kernel row inside: one run
              std::copy_n(xb + (static_cast<std::ptrdiff_t>(iy) * s.width + ix0) * C, k * C, row);
              continue;
            }
            for (int kx = 0; kx < k; ++kx) {
              const int ix = ix0 + kx;
              if (ix < 0 || ix >= s.width) {
                std::fill_n(row + kx * C, C, T(0));
              } else {
                std::copy_n(xb + (static_cast<std::ptrdiff_t>(iy) * s.width + ix) * C, C, row + kx * C);
              }
            }
          }
        }
      }
    }
  }

  /// dx (input_size x B) = the sum of cols' entries back onto the pixels they came from.
  void col2im(const T* cols, int batch, T* dx) const {
    const ConvShape& s = shape;
    const int C = s.in_channels, k = s.kernel, Ho = s.out_height(), Wo = s.out_width();
    const std::ptrdiff_t patch = s.patch_size(), image = s.input_size();
    std::fill_n(dx, image * batch, T(0));
    for (int bi = 0; bi < batch; ++bi) {
      T* xb = dx + bi * image;
      for (int oy = 0; oy < Ho; ++oy) {
        for (int ox = 0; ox < Wo; ++ox) {
          const T* col = cols + (ox + static_cast<std::ptrdiff_t>(Wo) * (oy + static_cast<std::ptrdiff_t>(Ho) * bi)) * patch;
          for (int ky = 0; ky < k; ++ky) {
            const int iy = oy * s.stride - s.padding + ky;
            if (iy < 0 || iy >= s.height) continue;
            for (int kx = 0; kx < k; ++kx) {
              const int ix = ox * s.stride - s.padding + kx;
              if (ix < 0 || ix >= s.width) continue;
              T* d = xb + (static_cast<std::ptrdiff_t>(iy) * s.width + ix) * C;
              const T* c = col + (static_cast<std::ptrdiff_t>(ky) * k + kx) * C;
              for (int ci = 0; ci < C; ++ci) d[ci] += c[ci];
            }
          }
        }
      }
    }
  }

  /// y (output_size x B) = conv(x) + b, through `cols` (patch_size x Ho Wo B scratch).
  void forward(const T* p, const T* x, int batch, T* cols, T* y) const {
    const int n = shape.out_height() * shape.out_width() * batch;
    im2col(x, batch, cols);
    Eigen::Map<const Matrix<T>> X(cols, shape.patch_size(), n);
    Eigen::Map<Matrix<T>> Y(y, shape.out_channels, n);
    Y.noalias() = W(p) * X;
    Y.colwise() += b(p);
  }

  /// dW += dy cols^T, db += the row sums of dy; with dx, dx = col2im(W^T dy) through
  /// `dcols` (patch_size x Ho Wo B scratch). `cols` is refilled from x (im2col is cheap
  /// next to the GEMMs, and so no per-step copy is kept).
  void backward(const T* p, T* g, const T* x, int batch, const T* dy, T* cols, T* dcols, T* dx) const {
    const int n = shape.out_height() * shape.out_width() * batch;
    im2col(x, batch, cols);
    Eigen::Map<const Matrix<T>> X(cols, shape.patch_size(), n);
    Eigen::Map<const Matrix<T>> dY(dy, shape.out_channels, n);
    Eigen::Map<Matrix<T>> dW(g + offset, shape.out_channels, shape.patch_size());
    Eigen::Map<Eigen::Matrix<T, Eigen::Dynamic, 1>> db(g + offset + shape.out_channels * shape.patch_size(),
                                                      shape.out_channels);
    dW.noalias() += dY * X.transpose();
    db += dY.rowwise().sum();
    if (dx == nullptr) return;
    Eigen::Map<Matrix<T>> dX(dcols, shape.patch_size(), n);
    dX.noalias() = W(p).transpose() * dY;
    col2im(dcols, batch, dx);
  }
};

}  // namespace aos::plan::nn
