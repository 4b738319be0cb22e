// The dataset adapters behind openSource(); each checks what it reads and names the file
// (and line) in its errors.
#pragma once

#include <memory>
#include <string>

#include "sensors/frame_source.h"

namespace flatland::sensors::internal {

using SourcePtr = std::unique_ptr<FrameSource>;

StatusOr<SourcePtr> openSevenScenes(const std::string& dir, int64_t max_frames);
StatusOr<SourcePtr> openTum(const std::string& dir, int64_t max_frames);
StatusOr<SourcePtr> openKarlsruhe(const std::string& dir, int64_t max_frames);
StatusOr<SourcePtr> openEuroc(const std::string& dir, int64_t max_frames);
StatusOr<SourcePtr> openMiddlebury(const std::string& dir, int64_t max_frames);
StatusOr<SourcePtr> openPcd(const std::string& dir, int64_t max_frames);

}  // namespace flatland::sensors::internal
