// gst:PIPELINE: a side-by-side stereo camera through OpenCV's GStreamer backend (a USB camera
// with v4l2src, an RTSP stream, or a file with filesrc ... ! decodebin). Each frame holds the
// left image in its left half and the right in its right half; both are turned grey and
// rectified with the calibration file, as EuRoC's raw pairs are.
#include <chrono>
#include <cmath>
#include <future>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <thread>

#include "sensors/internal/adapters.h"
#include "sensors/stereo_rectifier.h"

namespace flatland::sensors::internal {
namespace {

constexpr double kDefaultRate_hz = 30;  // when the stream does not say
// OpenCV waits for a pipeline that cannot start (an unknown element, a stream that never
// comes) for ever: it is opened on its own thread, given up after this.
constexpr auto kOpenTimeout = std::chrono::seconds(10);

// `pipeline` opened, or none when it fails or does not start within kOpenTimeout (the thread
// that waits on it is left to it).
std::optional<cv::VideoCapture> openPipeline(const std::string& pipeline) {
  auto opened = std::make_shared<std::promise<std::optional<cv::VideoCapture>>>();
  auto result = opened->get_future();
  std::thread([pipeline, opened] {
    cv::VideoCapture capture(pipeline, cv::CAP_GSTREAMER);
    opened->set_value(capture.isOpened() ? std::optional(std::move(capture)) : std::nullopt);
  }).detach();
  if (result.wait_for(kOpenTimeout) != std::future_status::ready) return std::nullopt;
  return result.get();
}

class GstSource : public FrameSource {
 public:
  GstSource(cv::VideoCapture capture, const StereoCalibration& calibration, std::string pipeline,
            int64_t max_frames)
      : capture_(std::move(capture)),
        rectifier_(calibration),
        pipeline_(std::move(pipeline)),
        max_frames_(max_frames) {
    info_.kind = "gst";
    info_.path = pipeline_;
    info_.has_right = true;
    info_.camera = rectifier_.camera();
    info_.baseline_m = rectifier_.baselineM();
    const double fps = capture_.get(cv::CAP_PROP_FPS);
    info_.nominal_rate_hz = fps > 0 && std::isfinite(fps) ? fps : kDefaultRate_hz;
  }

  const SourceInfo& info() const override { return info_; }

  StatusOr<bool> next(Frame& frame) override {
    if (max_frames_ > 0 && index_ >= max_frames_) return false;
    cv::Mat image;
    if (!capture_.read(image) || image.empty()) return false;  // the stream ended
    const int width = info_.camera.width, height = info_.camera.height;
    if (image.cols != 2 * width || image.rows != height)
      return invalidArgument("gst: frame " + std::to_string(index_) + " is " +
                             std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                             "; the calibration is for " + std::to_string(width) + "x" +
                             std::to_string(height) + " pairs side by side (" +
                             std::to_string(2 * width) + "x" + std::to_string(height) + ")");
    cv::Mat gray;
    if (image.channels() == 1) {
      gray = image;
    } else {
      cv::cvtColor(image, gray, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
    }
    frame = Frame();
    frame.index = index_++;
    frame.gray = GrayImage(width, height);
    frame.right_gray = GrayImage(width, height);
    gray(cv::Rect(0, 0, width, height)).copyTo(cv::Mat(height, width, CV_8UC1, frame.gray.data()));
    gray(cv::Rect(width, 0, width, height))
        .copyTo(cv::Mat(height, width, CV_8UC1, frame.right_gray.data()));
    rectifier_.apply(frame.gray, frame.right_gray);
    // The stream's clock where it has one; a frame period on from the last one otherwise.
    const double position_s = capture_.get(cv::CAP_PROP_POS_MSEC) / 1000;
    frame.timestamp_s = std::isfinite(position_s) && position_s > last_timestamp_s_
                            ? position_s
                            : last_timestamp_s_ + 1 / info_.nominal_rate_hz;
    last_timestamp_s_ = frame.timestamp_s;
    return true;
  }

 private:
  cv::VideoCapture capture_;
  StereoRectifier rectifier_;
  std::string pipeline_;
  int64_t max_frames_;
  SourceInfo info_;
  int64_t index_ = 0;
  double last_timestamp_s_ = -1;
};

}  // namespace

StatusOr<SourcePtr> openGstreamer(const std::string& pipeline,
                                  const std::string& stereo_calibration, int64_t max_frames) {
  if (stereo_calibration.empty())
    return invalidArgument(
        "gst: a side-by-side stereo camera needs its calibration: set "
        "source.stereo_calibration (flatland-calibrate stereo writes one)");
  ASSIGN_OR_RETURN(StereoCalibration calibration, readStereoCalibration(stereo_calibration));
  // OpenCV reads the frames from an appsink at the pipeline's end.
  const std::string full = pipeline.find("appsink") == std::string::npos
                               ? pipeline + " ! videoconvert ! appsink"
                               : pipeline;
  std::optional<cv::VideoCapture> capture = openPipeline(full);
  if (!capture)
    return unavailable("gst: GStreamer could not open '" + full +
                       "' within 10 s (a missing element or plugin, a device or file that is "
                       "not there, a stream that does not come; try it with gst-launch-1.0)");
  return SourcePtr(std::make_unique<GstSource>(std::move(*capture), calibration, full, max_frames));
}

}  // namespace flatland::sensors::internal
