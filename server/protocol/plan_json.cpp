#include "protocol/plan_json.h"

#include <algorithm>
#include <cctype>
#include <nlohmann/json.hpp>

namespace flatland::protocol {
namespace {

// "GAIT_FAST_WALK" -> "fast_walk": the enum's name without its prefix, in lower case.
std::string lowerWithoutPrefix(const std::string& name, const std::string& prefix) {
  std::string out = name.starts_with(prefix) ? name.substr(prefix.size()) : name;
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

}  // namespace

std::string planToJsonText(const v1::Plan& plan) {
  nlohmann::json segments = nlohmann::json::array();
  for (const v1::PlanSegment& s : plan.segments()) {
    nlohmann::json waypoints = nlohmann::json::array();
    for (const v1::Waypoint& w : s.waypoints())
      waypoints.push_back({w.x(), w.y(), w.z(), w.theta()});
    nlohmann::json features = nlohmann::json::array();
    for (const char* name : kCostFeatureNames) {
      const auto it = s.cost_breakdown().find(name);
      features.push_back(it == s.cost_breakdown().end() ? 0.0 : it->second);
    }
    segments.push_back({{"gait", lowerWithoutPrefix(v1::Gait_Name(s.gait()), "GAIT_")},
                        {"terrain", lowerWithoutPrefix(v1::Label_Name(s.terrain()), "LABEL_")},
                        {"cost", s.cost()},
                        {"length_m", s.length_m()},
                        {"features", std::move(features)},
                        {"waypoints", std::move(waypoints)}});
  }
  nlohmann::json out = {
      {"status", lowerWithoutPrefix(v1::PlanStatus_Name(plan.status()), "PLAN_STATUS_")},
      {"reached_goal", plan.status() == v1::PLAN_STATUS_SOLVED},
      {"cost", plan.total_cost()},
      {"planning_ms", plan.planning_time_ms()},
      {"planner", plan.planner()},
      {"expansions", plan.expansions()},
      {"segments", std::move(segments)}};
  if (!plan.message().empty()) out["message"] = plan.message();
  return out.dump();
}

}  // namespace flatland::protocol
