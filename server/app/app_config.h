// The whole configuration of flatland-server: one section per component, as in
// config/default.yaml. Each module is built from its own section by the app.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/status.h"
#include "mapping/mapping_config.h"
#include "odometry/odometry_config.h"
#include "planning/planning_config.h"
#include "relay/relay_config.h"
#include "sensors/sensors_config.h"
#include "service/service_config.h"
#include "stereo/stereo_config.h"
#include "streaming/streaming_config.h"

namespace flatland::app {

struct LoggingConfig {
  std::string level = "info";  // trace | debug | info | warn | error | off

  template <typename F>
  void fields(F& f) {
    f("level", level);
  }
  Status validate() const;
};

// Crash-safe map persistence (mapping/map_journal.h). A restart with the same state_dir
// restores the map; a replay resumes after its last persisted keyframe.
struct PersistenceConfig {
  std::string state_dir;  // empty: off
  int snapshot_every_keyframes = 100;
  int64_t snapshot_every_journal_mb = 64;  // or once the journal holds this many MiB

  template <typename F>
  void fields(F& f) {
    f("state_dir", state_dir);
    f("snapshot_every_keyframes", snapshot_every_keyframes);
    f("snapshot_every_journal_mb", snapshot_every_journal_mb);
  }
  Status validate() const;
};

// Threads inside the libraries. The pipeline's own threads (source, frontend, mapper, loop
// closure, planner, network) already keep 2 cores busy; OpenCV's worker pool (TBB, one per
// core) on top competes with them. With OpenCV's calls on their caller's thread,
// synthetic:two_level as fast as possible was faster in 6 of 6 alternated pairs of runs
// (0.7-12 %, mean 4.6 %), and Karlsruhe stereo played at 15 Hz had the lower median latency
// in 4 of 5 pairs (it dropped 1.8 of 60 frames on average, against 3.0).
struct ThreadsConfig {
  int opencv = 1;  // threads per OpenCV call (SGBM, optical flow, ORB); 0: one per core

  template <typename F>
  void fields(F& f) {
    f("opencv", opencv);
  }
  Status validate() const;
};

struct AppConfig {
  LoggingConfig logging;
  ThreadsConfig threads;
  sensors::SourceConfig source;
  sensors::SyntheticNoiseConfig synthetic_noise;
  stereo::StereoConfig stereo;
  odometry::OdometryConfig odometry;
  odometry::LoopClosureConfig loop_closure;
  mapping::MappingConfig mapping;
  planning::PlanningConfig planning;
  streaming::StreamingConfig streaming;
  service::ServiceConfig service;
  relay::RelayConfig relay;
  PersistenceConfig persistence;

  template <typename F>
  void fields(F& f) {
    f("logging", logging);
    f("threads", threads);
    f("source", source);
    f("synthetic_noise", synthetic_noise);
    f("stereo", stereo);
    f("odometry", odometry);
    f("loop_closure", loop_closure);
    f("mapping", mapping);
    f("planning", planning);
    f("streaming", streaming);
    f("service", service);
    f("relay", relay);
    f("persistence", persistence);
  }
};

// Loads `path` with `overrides` applied ("section.key=value"); every error names file:line.
StatusOr<AppConfig> loadAppConfig(const std::string& path,
                                  const std::vector<std::string>& overrides);

// The configuration file made for a source's kind, beside `default_path` (a street stereo
// profile, street.yaml, for kitti: sources), or none: used when no --config is given.
std::optional<std::string> sourceProfile(const std::string& source_uri,
                                         const std::string& default_path);

// `service` with the tokens of FLATLAND_VIEW_TOKEN / FLATLAND_CONTROL_TOKEN where the
// configuration leaves them empty (secrets stay out of files and command lines).
service::ServiceConfig withTokensFromEnvironment(service::ServiceConfig service);

}  // namespace flatland::app
