// A dense row-major image owned by Flatland code; OpenCV wraps its buffer without copying in
// the adapters (cv::Mat(height, width, type, data())). Pixel (x, y): column x, row y.
#pragma once

#include <cstdint>
#include <vector>

#include "core/check.h"

namespace flatland {

struct Rgb8 {
  uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb8&, const Rgb8&) = default;
};

template <typename T>
class Image {
 public:
  Image() = default;
  Image(int width, int height, T fill = T{})
      : width_(width), height_(height), data_(static_cast<size_t>(width) * height, fill) {
    FLATLAND_CHECK(width >= 0 && height >= 0, "image size must be non-negative");
  }

  int width() const { return width_; }
  int height() const { return height_; }
  bool empty() const { return data_.empty(); }
  size_t size() const { return data_.size(); }

  T& at(int x, int y) { return data_[static_cast<size_t>(y) * width_ + x]; }
  const T& at(int x, int y) const { return data_[static_cast<size_t>(y) * width_ + x]; }
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width_ && y < height_; }

  T* data() { return data_.data(); }
  const T* data() const { return data_.data(); }
  T* row(int y) { return data_.data() + static_cast<size_t>(y) * width_; }
  const T* row(int y) const { return data_.data() + static_cast<size_t>(y) * width_; }

 private:
  int width_ = 0, height_ = 0;
  std::vector<T> data_;
};

using GrayImage = Image<uint8_t>;
using ColorImage = Image<Rgb8>;
using DepthImage = Image<float>;  // metres along the optical axis; NaN = no measurement

}  // namespace flatland
