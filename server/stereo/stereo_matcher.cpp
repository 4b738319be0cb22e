#include "stereo/stereo_matcher.h"

#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "stereo/internal/disparity_bands.h"

namespace flatland::stereo {
namespace {
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

int sgbmMode(const std::string& algorithm) {
  if (algorithm == "sgbm_3way") return cv::StereoSGBM::MODE_SGBM_3WAY;
  if (algorithm == "hh") return cv::StereoSGBM::MODE_HH;
  return cv::StereoSGBM::MODE_SGBM;
}
}  // namespace

struct StereoMatcher::Impl {
  StereoConfig config;
  cv::Ptr<cv::StereoMatcher> matcher;
  bool fill_holes = false;
};

StereoMatcher::StereoMatcher(const StereoConfig& config) : impl_(std::make_unique<Impl>()) {
  FLATLAND_CHECK(config.validate().ok(), "StereoMatcher needs a valid StereoConfig");
  impl_->config = config;
  impl_->fill_holes = config.fill_holes;
  const int b = config.block_size;
  // The matcher works on the downsampled pair: its disparities are in downsampled pixels.
  const int min_disparity = config.min_disparity / config.downsample;
  const int num_disparities = config.num_disparities / config.downsample;
  if (config.algorithm == "bm") {
    auto bm = cv::StereoBM::create(num_disparities, std::max(5, b | 1));
    bm->setMinDisparity(min_disparity);
    bm->setPreFilterCap(std::min(config.pre_filter_cap, 63));
    bm->setUniquenessRatio(config.uniqueness_ratio);
    bm->setSpeckleWindowSize(config.speckle_window_size);
    bm->setSpeckleRange(config.speckle_range);
    bm->setDisp12MaxDiff(config.disp12_max_diff);
    impl_->matcher = bm;
  } else {
    impl_->matcher = cv::StereoSGBM::create(
        min_disparity, num_disparities, b, config.p1 > 0 ? config.p1 : 8 * b * b,
        config.p2 > 0 ? config.p2 : 32 * b * b, config.disp12_max_diff, config.pre_filter_cap,
        config.uniqueness_ratio, config.speckle_window_size, config.speckle_range,
        sgbmMode(config.algorithm));
  }
}

StereoMatcher::~StereoMatcher() = default;
StereoMatcher::StereoMatcher(StereoMatcher&&) noexcept = default;
StereoMatcher& StereoMatcher::operator=(StereoMatcher&&) noexcept = default;

StatusOr<DisparityImage> StereoMatcher::compute(const GrayImage& left,
                                                const GrayImage& right) const {
  if (left.empty() || right.empty()) return invalidArgument("stereo: empty image");
  if (left.width() != right.width() || left.height() != right.height()) {
    return invalidArgument("stereo: left and right images differ in size");
  }
  const int max_disparity = impl_->config.min_disparity + impl_->config.num_disparities;
  if (left.width() <= max_disparity) {
    return invalidArgument("stereo: image width " + std::to_string(left.width()) +
                           " is not larger than the disparity range " +
                           std::to_string(max_disparity));
  }
  const cv::Mat l(left.height(), left.width(), CV_8UC1, const_cast<uint8_t*>(left.data()));
  const cv::Mat r(right.height(), right.width(), CV_8UC1, const_cast<uint8_t*>(right.data()));
  const StereoConfig& config = impl_->config;
  const int ds = config.downsample;
  const int min_disparity = config.min_disparity / ds,
            num_disparities = config.num_disparities / ds;
  // 16-bit, 4 fractional bits, in downsampled pixels; below the band's minimum: none.
  cv::Mat fixed;
  std::vector<internal::DisparityBand> bands;
  try {
    cv::Mat l_matched = l, r_matched = r;
    if (ds != 1) {
      const cv::Size small(left.width() / ds, left.height() / ds);
      cv::resize(l, l_matched, small, 0, 0, cv::INTER_AREA);
      cv::resize(r, r_matched, small, 0, 0, cv::INTER_AREA);
    }
    bands = config.coarse_range ? internal::disparityBands(l_matched, r_matched, min_disparity,
                                                           num_disparities, config)
                                : std::vector<internal::DisparityBand>{
                                      {0, l_matched.rows, min_disparity, num_disparities}};
    if (bands.size() == 1) {
      impl_->matcher->setMinDisparity(bands[0].min_disparity);
      impl_->matcher->setNumDisparities(bands[0].num_disparities);
      impl_->matcher->compute(l_matched, r_matched, fixed);
    } else {
      fixed.create(l_matched.size(), CV_16S);
      for (const auto& band : bands) {
        const int pad = internal::contextRows(band.row_end - band.row_begin, config);
        const int from = std::max(0, band.row_begin - pad);
        const int to = std::min(l_matched.rows, band.row_end + pad);
        cv::Mat band_fixed;
        impl_->matcher->setMinDisparity(band.min_disparity);
        impl_->matcher->setNumDisparities(band.num_disparities);
        impl_->matcher->compute(l_matched.rowRange(from, to), r_matched.rowRange(from, to),
                                band_fixed);
        band_fixed.rowRange(band.row_begin - from, band.row_end - from)
            .copyTo(fixed.rowRange(band.row_begin, band.row_end));
      }
    }
  } catch (const cv::Exception& e) {
    return internalError(std::string("stereo matching failed: ") + e.what());
  }
  // Back to full size: each pixel takes its downsampled pixel's disparity, times ds.
  DisparityImage disparity(left.width(), left.height());
  const float to_pixels = static_cast<float>(ds) / 16.0f;
  for (const auto& band : bands) {
    // A band's search cut short of the configured range: a best match on its last disparity
    // there may lie beyond it (something nearer or farther than the coarse match saw).
    const int band_max = band.min_disparity + band.num_disparities;
    const int invalid_below =
        (band.min_disparity + (band.min_disparity > min_disparity ? 1 : 0)) * 16;
    const int invalid_above =
        band_max < min_disparity + num_disparities ? (band_max - 2) * 16 : INT16_MAX;
    const int end = &band == &bands.back() ? disparity.height() : band.row_end * ds;
    for (int y = band.row_begin * ds; y < end; ++y) {
      const int16_t* row = fixed.ptr<int16_t>(std::min(y / ds, fixed.rows - 1));
      float* out = disparity.row(y);
      auto convert = [&](int16_t v) {
        return v < invalid_below || v > invalid_above || v <= 0 ? kNaN : v * to_pixels;
      };
      if (ds == 1) {
        for (int x = 0; x < disparity.width(); ++x) out[x] = convert(row[x]);
      } else {
        for (int x = 0; x < disparity.width(); ++x)
          out[x] = convert(row[std::min(x / ds, fixed.cols - 1)]);
      }
    }
  }
  if (impl_->fill_holes) fillHoles(disparity);
  return disparity;
}

void fillHoles(DisparityImage& disparity) {
  const int w = disparity.width();
  std::vector<float> left_valid(w);
  for (int y = 0; y < disparity.height(); ++y) {
    float* row = disparity.row(y);
    float last = kNaN;
    for (int x = 0; x < w; ++x) {
      if (!std::isnan(row[x])) last = row[x];
      left_valid[x] = last;
    }
    float next = kNaN;
    for (int x = w - 1; x >= 0; --x) {
      if (!std::isnan(row[x])) {
        next = row[x];
        continue;
      }
      const float a = left_valid[x], b = next;
      row[x] = std::isnan(a) ? b : std::isnan(b) ? a : std::min(a, b);
    }
  }
}

DepthImage disparityToDepth(const DisparityImage& disparity, double fx, double baseline_m,
                            double offset_px, double max_depth_m) {
  DepthImage depth(disparity.width(), disparity.height());
  const double fb = fx * baseline_m;
  for (size_t i = 0; i < disparity.size(); ++i) {
    const double d = disparity.data()[i] + offset_px;
    const double z = d > 0 ? fb / d : kNaN;
    depth.data()[i] =
        (std::isfinite(z) && z > 0 && z <= max_depth_m) ? static_cast<float>(z) : kNaN;
  }
  return depth;
}

sensors::PointCloud depthToCloud(const DepthImage& depth, const sensors::PinholeCamera& camera,
                                 const ColorImage& color) {
  sensors::PointCloud cloud;
  cloud.width = depth.width();
  cloud.height = depth.height();
  cloud.points_C.resize(depth.size());
  const bool colored = color.width() == depth.width() && color.height() == depth.height();
  if (colored) cloud.colors.assign(color.data(), color.data() + color.size());
  const float inv_fx = static_cast<float>(1.0 / camera.fx),
              inv_fy = static_cast<float>(1.0 / camera.fy);
  for (int y = 0; y < depth.height(); ++y) {
    const float* row = depth.row(y);
    for (int x = 0; x < depth.width(); ++x) {
      const float z = row[x];
      cloud.points_C[static_cast<size_t>(y) * depth.width() + x] =
          std::isnan(z) ? Eigen::Vector3f::Constant(kNaN)
                        : Eigen::Vector3f((x - static_cast<float>(camera.cx)) * inv_fx * z,
                                          (y - static_cast<float>(camera.cy)) * inv_fy * z, z);
    }
  }
  return cloud;
}

DisparityError evaluateDisparity(const DisparityImage& estimate, const Image<float>& truth,
                                 double threshold_px) {
  DisparityError error;
  int64_t bad = 0, estimated = 0;
  for (size_t i = 0; i < truth.size() && i < estimate.size(); ++i) {
    const float t = truth.data()[i];
    if (std::isnan(t)) continue;
    ++error.evaluated_pixels;
    const float e = estimate.data()[i];
    if (std::isnan(e)) {
      ++bad;
      continue;
    }
    ++estimated;
    if (std::abs(e - t) > threshold_px) ++bad;
  }
  if (error.evaluated_pixels > 0) {
    error.bad_fraction = static_cast<double>(bad) / error.evaluated_pixels;
    error.density = static_cast<double>(estimated) / error.evaluated_pixels;
  }
  return error;
}

}  // namespace flatland::stereo
