// Reading numeric text files (pose lists, calibration, index files) with errors that name
// the file and the line, and writing any file atomically.
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "core/pose.h"
#include "core/status.h"

namespace flatland {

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

// Writes `bytes` to `path` atomically (temporary file, fsync, rename, fsync of the folder):
// a reader sees the old file or the whole new one, also after a crash.
Status writeFileAtomically(const std::string& path, const std::string& bytes);

// Whether writeFileAtomically(path, ...) could write there now: creates and removes its
// temporary file. An error says why not (no such folder, a folder at `path`, no permission).
Status checkWritableFile(const std::string& path);

}  // namespace flatland
