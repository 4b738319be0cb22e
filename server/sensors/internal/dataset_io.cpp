#include "sensors/internal/dataset_io.h"

#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sensors/internal/mat_images.h"

namespace flatland::sensors::internal {
namespace {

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

StatusOr<GrayImage> readGray(const std::string& path) {
  ASSIGN_OR_RETURN(cv::Mat mat, readMat(path, cv::IMREAD_GRAYSCALE));
  return grayFromMat(mat);
}

StatusOr<ColorImage> readColor(const std::string& path) {
  ASSIGN_OR_RETURN(cv::Mat mat, readMat(path, cv::IMREAD_COLOR));
  return colorFromBgr(mat);
}

StatusOr<DepthImage> readDepth16(const std::string& path, double units_per_metre) {
  ASSIGN_OR_RETURN(cv::Mat mat, readMat(path, cv::IMREAD_ANYDEPTH));
  return depthFromMat(mat, units_per_metre, path);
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

std::string joinPath(const std::string& dir, const std::string& name) {
  return (std::filesystem::path(dir) / name).string();
}

}  // namespace flatland::sensors::internal
