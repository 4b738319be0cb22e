// The one JSON form of a plan, for scripts: the answer of POST /api/v1/plan and of
// `flatland-cli plan --json` alike (docs/protocol.md):
//   {"status": "solved" | "partial" | "no_path" | "invalid_request" | "timeout",
//    "message": "...",                                    (when the planner says something)
//    "reached_goal", "cost", "planning_ms", "planner", "expansions",
//    "segments": [{"gait": "fast_walk", "terrain": "ground", "cost", "length_m",
//                  "features": [7 numbers, in kCostFeatureNames order],
//                  "waypoints": [[x, y, z, theta], ...]}]}     (metres, radians, frame W)
#pragma once

#include <string>

#include "flatland/v1/flatland.pb.h"

namespace flatland::protocol {

// The names of the seven execution-cost features of JFR 2009 section 6.3 in
// PlanSegment.cost_breakdown, in the order of the JSON "features" array.
inline constexpr const char* kCostFeatureNames[7] = {
    "roll_tilt",     "mean_sq_deviation", "max_deviation", "normal_pitch_roll",
    "normal_spread", "missing_data",      "gait"};

// `plan` as JSON text (one line).
std::string planToJsonText(const v1::Plan& plan);

}  // namespace flatland::protocol
