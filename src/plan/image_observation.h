#pragma once
// The CNN encoder's observation (docs/planner.md, "The CNN encoder"): the camera frame
// downsampled to 64 x 64 by averaging each output pixel's block of source pixels, as the
// paper's planner sees the RGB image. Encoder version 5 is RGB, version 6 adds depth as a
// fourth channel. Agent-side only: the frame's RGB and depth, nothing else.
//
// Layout: HWC (channel fastest), rows top first, as the CNN reads it (conv_layer.h).
// Every value is k / 255 for an integer k in [0, 255]: RGB is the block's mean byte, depth
// the block's mean depth / 5 m (clamped to 1; pixels without depth count as 5 m), both
// rounded to the nearest 1/255. So an observation is stored losslessly in one byte a value
// (the imitation data, train/imitation.cpp).

#include <cstdint>

#include "src/sim/env.h"

namespace aos::plan {

inline constexpr int kRgbImageEncoderVersion = 5;
inline constexpr int kRgbdImageEncoderVersion = 6;

/// The image channels of an encoder version: 3 for 5, 4 for 6, 0 for the fixed features.
int image_encoder_channels(int version);
inline bool is_image_encoder(int version) { return image_encoder_channels(version) > 0; }

/// Writes the 64 x 64 x `channels` (3 or 4) image of `o` to out[0, 64 * 64 * channels).
/// Allocates nothing. The frame must be at least 64 x 64.
void encode_image(const sim::Observation& o, int channels, float* out);

/// The byte of a value encode_image wrote (exact: round(255 v)), and back.
inline std::uint8_t image_value_byte(float v) { return static_cast<std::uint8_t>(v * 255.0f + 0.5f); }
inline float image_byte_value(std::uint8_t b) { return static_cast<float>(b) * (1.0f / 255.0f); }

}  // namespace aos::plan
