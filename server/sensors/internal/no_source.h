// The source `none`: no frames at all, for a server that only serves a stored map (--load-map
// or a state folder) to view, plan on and export.
#pragma once

#include "sensors/frame_source.h"

namespace flatland::sensors::internal {

class NoSource : public FrameSource {
 public:
  NoSource() {
    info_.kind = "none";
    info_.frame_count = 0;
  }
  const SourceInfo& info() const override { return info_; }
  StatusOr<bool> next(Frame&) override { return false; }

 private:
  SourceInfo info_;
};

}  // namespace flatland::sensors::internal
