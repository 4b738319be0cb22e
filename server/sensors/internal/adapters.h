// The dataset adapters behind openSource(); each checks what it reads and names the file
// (and line) in its errors.
#pragma once

#include <memory>
#include <string>

#include "sensors/frame_source.h"
#include "sensors/stereo_calibration.h"

namespace flatland::sensors::internal {

using SourcePtr = std::unique_ptr<FrameSource>;

StatusOr<SourcePtr> openSevenScenes(const std::string& dir, int64_t max_frames);
StatusOr<SourcePtr> openTum(const std::string& dir, int64_t max_frames);
StatusOr<SourcePtr> openKarlsruhe(const std::string& dir, int64_t max_frames);
StatusOr<SourcePtr> openEuroc(const std::string& dir, int64_t max_frames);
StatusOr<SourcePtr> openMiddlebury(const std::string& dir, int64_t max_frames);
StatusOr<SourcePtr> openPcd(const std::string& dir, int64_t max_frames);
// A side-by-side stereo camera through OpenCV's GStreamer backend, rectified with the
// calibration file `stereo_calibration` (docs/sensors.md).
StatusOr<SourcePtr> openGstreamer(const std::string& pipeline,
                                  const std::string& stereo_calibration, int64_t max_frames);

// An RGB-D camera through OpenNI2 (`uri` empty: the first device found), or a .oni recording.
StatusOr<SourcePtr> openOpenNi2(const std::string& uri, int64_t max_frames);

// The raw pair of an EuRoC (ASL) folder as a calibration: its cameras and p_C1 from p_C0.
StatusOr<StereoCalibration> readEurocStereoCalibration(const std::string& dir);

}  // namespace flatland::sensors::internal
