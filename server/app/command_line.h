// Command line of flatland-server. Parsing is separate from main() so it can be tested.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/status.h"

namespace flatland::app {

struct ServerOptions {
  bool help = false;
  bool version = false;
  bool print_config = false;
  bool headless = false;  // replay as fast as possible, write outputs, exit after the last frame
  bool realtime = false;  // with headless: at the recorded rate instead, dropping when behind
  std::string config_path = "config/default.yaml";
  bool config_given = false;                     // --config was on the command line
  std::vector<std::string> overrides;            // --set section.key=value, in order
  std::optional<std::string> source;             // --source KIND:PATH (= --set source.uri=...)
  std::optional<int64_t> max_frames;             // --max-frames N
  std::optional<std::string> report_path;        // --report FILE (JSON)
  std::optional<std::string> trace_path;         // --trace FILE (CSV, one row per frame)
  std::optional<std::string> ground_truth_path;  // --ground-truth FILE (TUM)
  std::optional<std::string> trajectory_path;    // --trajectory FILE (TUM)
  std::optional<std::string> save_map_path;      // --save-map FILE (.flmap)
  std::optional<std::string> load_map_path;      // --load-map FILE (.flmap)
  std::optional<std::string> state_dir;          // --state-dir DIR (= persistence.state_dir)
};

// Fails with InvalidArgument naming the bad flag or value; main prints usage and exits 2.
StatusOr<ServerOptions> parseServerCommandLine(int argc, const char* const* argv);
std::string serverUsage();

// The overrides implied by the options, after the explicit --set ones.
std::vector<std::string> effectiveOverrides(const ServerOptions& options);

}  // namespace flatland::app
