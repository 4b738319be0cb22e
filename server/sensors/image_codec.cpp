#include "sensors/image_codec.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "sensors/internal/mat_images.h"

namespace flatland::sensors {
namespace {

StatusOr<cv::Mat> decodeMat(std::string_view bytes, int flags, const std::string& what) {
  if (bytes.empty()) return invalidArgument(what + ": empty");
  cv::Mat image;
  try {
    const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8UC1,
                         const_cast<char*>(bytes.data()));
    image = cv::imdecode(buffer, flags);
  } catch (const cv::Exception& e) {
    return dataLoss(what + ": does not decode: " + e.what());
  }
  if (image.empty()) return dataLoss(what + ": does not decode as PNG or JPEG");
  return image;
}

std::string encode(const std::string& extension, const cv::Mat& mat,
                   const std::vector<int>& params = {}) {
  std::vector<uchar> bytes;
  cv::imencode(extension, mat, bytes, params);
  return std::string(bytes.begin(), bytes.end());
}

cv::Mat bgrOf(const ColorImage& image) {
  cv::Mat bgr;
  cv::cvtColor(cv::Mat(image.height(), image.width(), CV_8UC3, const_cast<Rgb8*>(image.data())),
               bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

}  // namespace

StatusOr<GrayImage> decodeGray(std::string_view bytes, const std::string& what) {
  ASSIGN_OR_RETURN(cv::Mat mat, decodeMat(bytes, cv::IMREAD_GRAYSCALE, what));
  return internal::grayFromMat(mat);
}

StatusOr<ColorImage> decodeColor(std::string_view bytes, const std::string& what) {
  ASSIGN_OR_RETURN(cv::Mat mat, decodeMat(bytes, cv::IMREAD_COLOR, what));
  return internal::colorFromBgr(mat);
}

StatusOr<DepthImage> decodeDepth16(std::string_view bytes, int width, int height,
                                   double units_per_metre, const std::string& what) {
  const size_t raw_bytes = static_cast<size_t>(width) * height * 2;
  if (width > 0 && height > 0 && bytes.size() == raw_bytes) {
    cv::Mat mat(height, width, CV_16UC1);
    std::memcpy(mat.data, bytes.data(), raw_bytes);  // little-endian, as this host
    return internal::depthFromMat(mat, units_per_metre, what);
  }
  ASSIGN_OR_RETURN(cv::Mat mat, decodeMat(bytes, cv::IMREAD_ANYDEPTH, what));
  return internal::depthFromMat(mat, units_per_metre, what);
}

std::string encodePng(const ColorImage& image) { return encode(".png", bgrOf(image)); }

std::string encodePng(const GrayImage& image) {
  return encode(
      ".png", cv::Mat(image.height(), image.width(), CV_8UC1, const_cast<uint8_t*>(image.data())));
}

std::string encodeJpeg(const ColorImage& image, int quality) {
  return encode(".jpg", bgrOf(image), {cv::IMWRITE_JPEG_QUALITY, quality});
}

std::string encodeDepth16Png(const DepthImage& depth, double units_per_metre) {
  cv::Mat mat(depth.height(), depth.width(), CV_16UC1);
  for (int y = 0; y < depth.height(); ++y) {
    uint16_t* row = mat.ptr<uint16_t>(y);
    for (int x = 0; x < depth.width(); ++x) {
      const double units = std::round(static_cast<double>(depth.at(x, y)) * units_per_metre);
      row[x] =
          std::isfinite(units) && units > 0 && units <= 65535 ? static_cast<uint16_t>(units) : 0;
    }
  }
  return encode(".png", mat);
}

ColorImage downscaled(const ColorImage& image, int width_px) {
  if (image.width() <= width_px) return image;
  const int height_px =
      std::max(1, static_cast<int>(
                      std::lround(static_cast<double>(image.height()) * width_px / image.width())));
  ColorImage small(width_px, height_px);
  cv::resize(cv::Mat(image.height(), image.width(), CV_8UC3, const_cast<Rgb8*>(image.data())),
             cv::Mat(height_px, width_px, CV_8UC3, small.data()), cv::Size(width_px, height_px), 0,
             0, cv::INTER_AREA);
  return small;
}

ColorImage toColor(const GrayImage& gray) {
  ColorImage color(gray.width(), gray.height());
  cv::cvtColor(cv::Mat(gray.height(), gray.width(), CV_8UC1, const_cast<uint8_t*>(gray.data())),
               cv::Mat(color.height(), color.width(), CV_8UC3, color.data()), cv::COLOR_GRAY2RGB);
  return color;
}

GrayImage toGray(const ColorImage& color) {
  GrayImage gray(color.width(), color.height());
  cv::cvtColor(cv::Mat(color.height(), color.width(), CV_8UC3, const_cast<Rgb8*>(color.data())),
               cv::Mat(gray.height(), gray.width(), CV_8UC1, gray.data()), cv::COLOR_RGB2GRAY);
  return gray;
}

}  // namespace flatland::sensors
