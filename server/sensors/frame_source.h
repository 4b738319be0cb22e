// FrameSource: frames in time order from a dataset, a synthetic world or a live sensor.
//
//   ASSIGN_OR_RETURN(auto source, openSource(config.source, config.synthetic_noise));
//   Frame frame;
//   while (true) { ASSIGN_OR_RETURN(bool got, source->next(frame)); if (!got) break; ... }
#pragma once

#include <memory>

#include "core/status.h"
#include "sensors/frame.h"
#include "sensors/sensors_config.h"

namespace flatland::sensors {

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual const SourceInfo& info() const = 0;
  // Fills `frame` with the next frame and returns true, or returns false after the last one.
  // Bad data (missing or corrupt image, bad number) is an error naming the file and line;
  // the source is then finished.
  virtual StatusOr<bool> next(Frame& frame) = 0;
  // Before the first next(): makes frame `index` the next one (a resumed replay), by reading
  // and dropping the frames before it unless the source can seek. Errors as next().
  virtual Status skipTo(int64_t index);
  // From any thread: a next() waiting for a live source's frame returns false now, and every
  // later one too (recordings never wait).
  virtual void interrupt() {}
};

// A synthetic world: NAME (config.worlds_dir/NAME.yaml) or a path to a world file.
std::string worldFile(const SourceConfig& config, const std::string& name_or_path);

// Opens `config.uri` ("KIND:PATH", or "none": no frames); honours max_frames. `noise` configures
// synthetic worlds.
StatusOr<std::unique_ptr<FrameSource>> openSource(const SourceConfig& config,
                                                  const SyntheticNoiseConfig& noise);

}  // namespace flatland::sensors
