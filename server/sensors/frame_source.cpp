#include "sensors/frame_source.h"

#include <filesystem>

#include "sensors/internal/adapters.h"
#include "sensors/internal/no_source.h"
#include "sensors/synthetic_source.h"

namespace flatland::sensors {

Status FrameSource::skipTo(int64_t index) {
  Frame dropped;
  for (int64_t i = 0; i < index; ++i) {
    ASSIGN_OR_RETURN(bool got, next(dropped));
    if (!got) break;
  }
  return okStatus();
}

std::string worldFile(const SourceConfig& config, const std::string& name_or_path) {
  if (name_or_path.find('/') != std::string::npos || name_or_path.ends_with(".yaml"))
    return name_or_path;
  return (std::filesystem::path(config.worlds_dir) / (name_or_path + ".yaml")).string();
}

StatusOr<std::unique_ptr<FrameSource>> openSource(const SourceConfig& config,
                                                  const SyntheticNoiseConfig& noise) {
  if (config.uri == "none") return std::unique_ptr<FrameSource>(new internal::NoSource());
  const size_t colon = config.uri.find(':');
  if (colon == std::string::npos) {
    return invalidArgument("source '" + config.uri + "': expected KIND:PATH");
  }
  const std::string kind = config.uri.substr(0, colon);
  const std::string path = config.uri.substr(colon + 1);
  if (path.empty() && kind != "openni2")
    return invalidArgument("source '" + config.uri + "': empty path");
  // Sources count max_frames from the recording's start.
  const int64_t max = config.max_frames > 0 ? config.first_frame + config.max_frames : 0;
  using namespace internal;
  StatusOr<SourcePtr> source = invalidArgument(
      "unknown source kind '" + kind +
      "' (expected synthetic, 7scenes, tum, kitti, euroc, middlebury, pcd, gst, openni2, or none)");
  if (kind == "synthetic") {
    auto synthetic = SyntheticSource::open(worldFile(config, path), noise, max);
    if (!synthetic.ok()) return synthetic.status();
    source = SourcePtr(std::move(synthetic).value());
  } else if (kind == "7scenes") {
    source = openSevenScenes(path, max);
  } else if (kind == "tum") {
    source = openTum(path, max);
  } else if (kind == "kitti") {
    source = openKarlsruhe(path, max);
  } else if (kind == "euroc") {
    source = openEuroc(path, max);
  } else if (kind == "middlebury") {
    source = openMiddlebury(path, max);
  } else if (kind == "pcd") {
    source = openPcd(path, max);
  } else if (kind == "gst") {
    source = openGstreamer(path, config.stereo_calibration, max);
  } else if (kind == "openni2") {
    source = openOpenNi2(path, max);
  }
  if (source.ok() && config.first_frame > 0) RETURN_IF_ERROR((*source)->skipTo(config.first_frame));
  return source;
}

}  // namespace flatland::sensors
