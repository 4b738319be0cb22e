// Reading helpers shared by the dataset adapters: images read through OpenCV with errors
// that name the file (the text helpers are core/text_file.h).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/image.h"
#include "core/pose.h"
#include "core/status.h"
#include "core/text_file.h"
#include "sensors/camera.h"
#include "sensors/image_codec.h"

namespace flatland::sensors::internal {

// Image readers; errors name the file (missing, unreadable, wrong size or depth).
StatusOr<GrayImage> readGray(const std::string& path);
StatusOr<ColorImage> readColor(const std::string& path);
// 16-bit depth PNG to metres: value / `units_per_metre`; 0 = no measurement (NaN).
StatusOr<DepthImage> readDepth16(const std::string& path, double units_per_metre);
// A PFM image (single channel) as floats; infinities become NaN.
StatusOr<Image<float>> readPfm(const std::string& path);

// "DIR/name" with a single separator.
std::string joinPath(const std::string& dir, const std::string& name);

}  // namespace flatland::sensors::internal
