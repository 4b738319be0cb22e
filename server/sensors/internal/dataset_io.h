// Reading helpers shared by the dataset adapters: text files split into numbered lines,
// numbers parsed with errors that name file and line, images read through OpenCV with
// errors that name the file.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/image.h"
#include "core/pose.h"
#include "core/status.h"
#include "sensors/camera.h"

namespace flatland::sensors::internal {

struct TextLine {
  int number;        // 1-based
  std::string text;  // without the newline
};

// The lines of a text file, or NotFound naming it. `skip_comments` drops empty lines and
// lines starting with '#'.
StatusOr<std::vector<TextLine>> readLines(const std::string& path, bool skip_comments = true);

// Splits on whitespace and/or commas.
std::vector<std::string> splitFields(std::string_view line);

// Parses every field of `fields` (from `first` on) as a number; an error names path:line.
StatusOr<std::vector<double>> parseNumbers(const std::vector<std::string>& fields, size_t first,
                                           const std::string& path, int line);
StatusOr<double> parseNumber(const std::string& field, const std::string& path, int line);

// 4x4 or 3x4 row-major matrix from a text file of numbers (e.g. 7-Scenes pose files).
StatusOr<Eigen::Matrix4d> readMatrixFile(const std::string& path, int rows);

// Pose from "tx ty tz qx qy qz qw" (TUM order).
Pose poseFromTum(const std::vector<double>& v);

// Image readers; errors name the file (missing, unreadable, wrong size or depth).
StatusOr<GrayImage> readGray(const std::string& path);
StatusOr<ColorImage> readColor(const std::string& path);
// 16-bit depth PNG to metres: value / `units_per_metre`; 0 = no measurement (NaN).
StatusOr<DepthImage> readDepth16(const std::string& path, double units_per_metre);
// A PFM image (single channel) as floats; infinities become NaN.
StatusOr<Image<float>> readPfm(const std::string& path);
// GrayImage from a colour image (ITU-R BT.601 weights, as OpenCV's cvtColor).
GrayImage toGray(const ColorImage& color);

// "DIR/name" with a single separator.
std::string joinPath(const std::string& dir, const std::string& name);

}  // namespace flatland::sensors::internal
