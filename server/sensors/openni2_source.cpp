// openni2:[URI|FILE.oni]: an RGB-D camera through OpenNI2 (Kinect, Xtion, Astra; Debian's
// libopenni2 and its drivers) or a recording of one: depth registered to colour by the
// device where it can, the colour camera's intrinsics from its field of view, the device's
// timestamps. With no URI, the first device found.
#include <OpenNI.h>

#include <cmath>
#include <mutex>

#include "sensors/image_codec.h"
#include "sensors/internal/adapters.h"

namespace flatland::sensors::internal {
namespace {

// OpenNI2 is initialised once per process and stays so (shutting it down while another
// source has it open would close that one).
Status initialiseOpenNi() {
  static std::once_flag once;
  static openni::Status status = openni::STATUS_OK;
  static std::string error;
  std::call_once(once, [] {
    status = openni::OpenNI::initialize();
    error = openni::OpenNI::getExtendedError();
  });
  if (status != openni::STATUS_OK) return unavailable("openni2: OpenNI2 did not start: " + error);
  return okStatus();
}

std::string devicesFound() {
  openni::Array<openni::DeviceInfo> devices;
  openni::OpenNI::enumerateDevices(&devices);
  if (devices.getSize() == 0) return "none";
  std::string names;
  for (int i = 0; i < devices.getSize(); ++i)
    names += std::string(i ? ", " : "") + devices[i].getUri() + " (" + devices[i].getVendor() +
             " " + devices[i].getName() + ")";
  return names;
}

class OpenNi2Source : public FrameSource {
 public:
  OpenNi2Source(std::unique_ptr<openni::Device> device, std::unique_ptr<openni::VideoStream> depth,
                std::unique_ptr<openni::VideoStream> color, std::string uri, int64_t max_frames)
      : device_(std::move(device)),
        depth_(std::move(depth)),
        color_(std::move(color)),
        max_frames_(max_frames) {
    const openni::VideoMode mode = color_->getVideoMode();
    info_.kind = "openni2";
    info_.path = std::move(uri);
    info_.has_color = info_.has_depth = true;
    const int width = mode.getResolutionX(), height = mode.getResolutionY();
    // A pinhole whose field of view is the colour stream's, centred.
    const double fx = width / (2 * std::tan(color_->getHorizontalFieldOfView() / 2));
    const double fy = height / (2 * std::tan(color_->getVerticalFieldOfView() / 2));
    info_.camera = {width, height, fx, fy, (width - 1) / 2.0, (height - 1) / 2.0, {}};
    info_.nominal_rate_hz = mode.getFps() > 0 ? mode.getFps() : 30;
    if (auto* playback = device_->getPlaybackControl()) {
      playback->setRepeatEnabled(false);
      info_.frame_count = playback->getNumberOfFrames(*color_);
    }
  }
  ~OpenNi2Source() override {
    depth_->stop();
    color_->stop();
  }

  const SourceInfo& info() const override { return info_; }

  StatusOr<bool> next(Frame& frame) override {
    if (max_frames_ > 0 && index_ >= max_frames_) return false;
    openni::VideoFrameRef depth, color;
    if (depth_->readFrame(&depth) != openni::STATUS_OK ||
        color_->readFrame(&color) != openni::STATUS_OK)
      return false;  // the device went away, or the recording ended
    if (depth.getWidth() != info_.camera.width || depth.getHeight() != info_.camera.height)
      return invalidArgument("openni2: depth " + std::to_string(depth.getWidth()) + "x" +
                             std::to_string(depth.getHeight()) + " and colour " +
                             std::to_string(info_.camera.width) + "x" +
                             std::to_string(info_.camera.height) +
                             ": the device does not register them; set both to one mode");
    const openni::PixelFormat depth_format = depth.getVideoMode().getPixelFormat();
    if (depth_format != openni::PIXEL_FORMAT_DEPTH_1_MM &&
        depth_format != openni::PIXEL_FORMAT_DEPTH_100_UM)
      return invalidArgument("openni2: depth pixel format " + std::to_string(depth_format) +
                             ", expected 1 mm or 100 um units");
    if (color.getVideoMode().getPixelFormat() != openni::PIXEL_FORMAT_RGB888)
      return invalidArgument("openni2: colour pixel format " +
                             std::to_string(color.getVideoMode().getPixelFormat()) +
                             ", expected RGB888");
    const double metres_per_unit = depth_format == openni::PIXEL_FORMAT_DEPTH_100_UM ? 1e-4 : 1e-3;
    frame = Frame();
    frame.index = index_++;
    frame.timestamp_s = static_cast<double>(color.getTimestamp()) * 1e-6;
    const int w = info_.camera.width, h = info_.camera.height;
    frame.depth = DepthImage(w, h);
    frame.color = ColorImage(w, h);
    const auto* units = static_cast<const uint16_t*>(depth.getData());
    const auto* rgb = static_cast<const openni::RGB888Pixel*>(color.getData());
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const uint16_t d = units[y * depth.getStrideInBytes() / 2 + x];
        frame.depth.at(x, y) = d == 0 ? std::nanf("") : static_cast<float>(d * metres_per_unit);
        const openni::RGB888Pixel& p = rgb[y * color.getStrideInBytes() / 3 + x];
        frame.color.at(x, y) = {p.r, p.g, p.b};
      }
    frame.gray = toGray(frame.color);
    return true;
  }

 private:
  std::unique_ptr<openni::Device> device_;
  std::unique_ptr<openni::VideoStream> depth_, color_;
  int64_t max_frames_;
  SourceInfo info_;
  int64_t index_ = 0;
};

}  // namespace

StatusOr<SourcePtr> openOpenNi2(const std::string& uri, int64_t max_frames) {
  RETURN_IF_ERROR(initialiseOpenNi());
  auto device = std::make_unique<openni::Device>();
  const std::string what = uri.empty() ? "the first RGB-D device" : "'" + uri + "'";
  if (device->open(uri.empty() ? openni::ANY_DEVICE : uri.c_str()) != openni::STATUS_OK)
    return notFound("openni2: could not open " + what + " (" + openni::OpenNI::getExtendedError() +
                    "); devices found: " + devicesFound() +
                    " (OpenNI2 drivers: Debian's libopenni2-0 for PrimeSense, Xtion and Kinect; "
                    "a recording: openni2:FILE.oni)");
  auto depth = std::make_unique<openni::VideoStream>();
  auto color = std::make_unique<openni::VideoStream>();
  if (depth->create(*device, openni::SENSOR_DEPTH) != openni::STATUS_OK ||
      color->create(*device, openni::SENSOR_COLOR) != openni::STATUS_OK)
    return invalidArgument("openni2: " + what + " has no depth and colour streams (" +
                           openni::OpenNI::getExtendedError() + ")");
  if (device->isImageRegistrationModeSupported(openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR))
    device->setImageRegistrationMode(openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR);
  device->setDepthColorSyncEnabled(true);
  if (depth->start() != openni::STATUS_OK || color->start() != openni::STATUS_OK)
    return unavailable("openni2: " + what + " did not start streaming (" +
                       openni::OpenNI::getExtendedError() + ")");
  return SourcePtr(std::make_unique<OpenNi2Source>(std::move(device), std::move(depth),
                                                   std::move(color), uri, max_frames));
}

}  // namespace flatland::sensors::internal
