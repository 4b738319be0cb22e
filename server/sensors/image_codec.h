// Images to and from compressed bytes (PNG, JPEG, 16-bit depth PNG) through OpenCV, for the
// robot link: errors name `what` (the message field) and say what was wrong.
#pragma once

#include <string>
#include <string_view>

#include "core/image.h"
#include "core/status.h"

namespace flatland::sensors {

// A PNG or JPEG, grey or colour, as grey; DataLoss when it does not decode.
StatusOr<GrayImage> decodeGray(std::string_view bytes, const std::string& what);
// A PNG or JPEG as colour (a grey image comes out grey in every channel).
StatusOr<ColorImage> decodeColor(std::string_view bytes, const std::string& what);
// A 16-bit PNG, or raw little-endian uint16 rows of `width` x `height`, to metres:
// value / `units_per_metre`, 0 = no measurement (NaN).
StatusOr<DepthImage> decodeDepth16(std::string_view bytes, int width, int height,
                                   double units_per_metre, const std::string& what);

std::string encodePng(const ColorImage& image);
std::string encodePng(const GrayImage& image);
// `quality` 0..100 (OpenCV's default is 95).
std::string encodeJpeg(const ColorImage& image, int quality);
// Metres to a 16-bit PNG of round(depth * units_per_metre); NaN, <= 0 and values past the
// 16-bit range become 0 (no measurement).
std::string encodeDepth16Png(const DepthImage& depth, double units_per_metre);

// `image` area-averaged down to `width_px` wide, its aspect kept (as it is when not wider).
ColorImage downscaled(const ColorImage& image, int width_px);
// A grey image as colour, grey in every channel.
ColorImage toColor(const GrayImage& gray);
// GrayImage from a colour image (ITU-R BT.601 weights, as OpenCV's cvtColor).
GrayImage toGray(const ColorImage& color);

}  // namespace flatland::sensors
