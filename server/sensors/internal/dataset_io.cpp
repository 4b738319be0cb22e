#include "sensors/internal/dataset_io.h"

#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace flatland::sensors::internal {
namespace {

std::string where(const std::string& path, int line) { return path + ":" + std::to_string(line); }

StatusOr<cv::Mat> readMat(const std::string& path, int flags) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return notFound("missing image " + path);
  cv::Mat image;
  try {
    image = cv::imread(path, flags);
  } catch (const cv::Exception& e) {
    return dataLoss("cannot decode image " + path + ": " + e.what());
  }
  if (image.empty()) return dataLoss("cannot decode image " + path + " (corrupt or truncated?)");
  return image;
}

}  // namespace

StatusOr<std::vector<TextLine>> readLines(const std::string& path, bool skip_comments) {
  std::ifstream in(path);
  if (!in) return notFound("cannot open " + path);
  std::vector<TextLine> lines;
  std::string text;
  for (int number = 1; std::getline(in, text); ++number) {
    if (!text.empty() && text.back() == '\r') text.pop_back();
    if (skip_comments) {
      const size_t first = text.find_first_not_of(" \t");
      if (first == std::string::npos || text[first] == '#') continue;
    }
    lines.push_back({number, text});
  }
  return lines;
}

std::vector<std::string> splitFields(std::string_view line) {
  std::vector<std::string> fields;
  std::string current;
  for (char c : line) {
    if (c == ' ' || c == '\t' || c == ',') {
      if (!current.empty()) fields.push_back(std::move(current));
      current.clear();
    } else {
      current += c;
    }
  }
  if (!current.empty()) fields.push_back(std::move(current));
  return fields;
}

StatusOr<double> parseNumber(const std::string& field, const std::string& path, int line) {
  double value = 0;
  const char* end = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), end, value);
  if (ec != std::errc() || ptr != end) {
    return invalidArgument(where(path, line) + ": expected a number, got '" + field + "'");
  }
  return value;
}

StatusOr<std::vector<double>> parseNumbers(const std::vector<std::string>& fields, size_t first,
                                           const std::string& path, int line) {
  std::vector<double> values;
  for (size_t i = first; i < fields.size(); ++i) {
    ASSIGN_OR_RETURN(double v, parseNumber(fields[i], path, line));
    values.push_back(v);
  }
  return values;
}

StatusOr<Eigen::Matrix4d> readMatrixFile(const std::string& path, int rows) {
  ASSIGN_OR_RETURN(auto lines, readLines(path));
  std::vector<double> values;
  for (const auto& line : lines) {
    ASSIGN_OR_RETURN(auto numbers, parseNumbers(splitFields(line.text), 0, path, line.number));
    values.insert(values.end(), numbers.begin(), numbers.end());
  }
  if (values.size() != static_cast<size_t>(rows) * 4) {
    return invalidArgument(path + ": expected a " + std::to_string(rows) + "x4 matrix, got " +
                           std::to_string(values.size()) + " numbers");
  }
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < 4; ++c) T(r, c) = values[r * 4 + c];
  }
  if (!T.allFinite()) return invalidArgument(path + ": matrix has non-finite entries");
  return T;
}

Pose poseFromTum(const std::vector<double>& v) {
  return Pose(Eigen::Quaterniond(v[6], v[3], v[4], v[5]), Eigen::Vector3d(v[0], v[1], v[2]));
}

StatusOr<GrayImage> readGray(const std::string& path) {
  ASSIGN_OR_RETURN(cv::Mat mat, readMat(path, cv::IMREAD_GRAYSCALE));
  GrayImage image(mat.cols, mat.rows);
  cv::Mat wrapped(mat.rows, mat.cols, CV_8UC1, image.data());
  mat.copyTo(wrapped);  // same size and type: copies into our buffer
  return image;
}

StatusOr<ColorImage> readColor(const std::string& path) {
  ASSIGN_OR_RETURN(cv::Mat mat, readMat(path, cv::IMREAD_COLOR));
  ColorImage image(mat.cols, mat.rows);
  cv::cvtColor(mat, cv::Mat(mat.rows, mat.cols, CV_8UC3, image.data()), cv::COLOR_BGR2RGB);
  return image;
}

StatusOr<DepthImage> readDepth16(const std::string& path, double units_per_metre) {
  ASSIGN_OR_RETURN(cv::Mat mat, readMat(path, cv::IMREAD_ANYDEPTH));
  if (mat.type() != CV_16UC1) {
    return invalidArgument(path + ": depth image must be 16-bit single channel");
  }
  DepthImage depth(mat.cols, mat.rows);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < mat.rows; ++y) {
    const uint16_t* row = mat.ptr<uint16_t>(y);
    for (int x = 0; x < mat.cols; ++x) {
      depth.at(x, y) = row[x] == 0 ? nan : static_cast<float>(row[x] / units_per_metre);
    }
  }
  return depth;
}

StatusOr<Image<float>> readPfm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return notFound("missing PFM " + path);
  std::string magic;
  int width = 0, height = 0;
  double scale = 0;
  in >> magic >> width >> height >> scale;
  in.get();  // the single whitespace before the raster
  if (!in || magic != "Pf") {
    return invalidArgument(path + ": not a single-channel PFM (magic '" + magic + "')");
  }
  if (width <= 0 || height <= 0 || width > 100000 || height > 100000) {
    return invalidArgument(path + ": bad PFM size " + std::to_string(width) + "x" +
                           std::to_string(height));
  }
  std::vector<float> raster(static_cast<size_t>(width) * height);
  in.read(reinterpret_cast<char*>(raster.data()),
          static_cast<std::streamsize>(raster.size() * sizeof(float)));
  if (in.gcount() != static_cast<std::streamsize>(raster.size() * sizeof(float))) {
    return dataLoss(path + ": truncated PFM raster");
  }
  const bool little_endian_file = scale < 0;
  Image<float> image(width, height);
  for (int y = 0; y < height; ++y) {  // PFM rows run bottom to top
    for (int x = 0; x < width; ++x) {
      float v = raster[static_cast<size_t>(height - 1 - y) * width + x];
      if (!little_endian_file) {
        uint32_t bits;
        std::memcpy(&bits, &v, 4);
        bits = __builtin_bswap32(bits);
        std::memcpy(&v, &bits, 4);
      }
      image.at(x, y) = std::isfinite(v) ? v : std::numeric_limits<float>::quiet_NaN();
    }
  }
  return image;
}

GrayImage toGray(const ColorImage& color) {
  GrayImage gray(color.width(), color.height());
  cv::cvtColor(cv::Mat(color.height(), color.width(), CV_8UC3, const_cast<Rgb8*>(color.data())),
               cv::Mat(gray.height(), gray.width(), CV_8UC1, gray.data()), cv::COLOR_RGB2GRAY);
  return gray;
}

std::string joinPath(const std::string& dir, const std::string& name) {
  return (std::filesystem::path(dir) / name).string();
}

}  // namespace flatland::sensors::internal
