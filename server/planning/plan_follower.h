// Follows a plan from the robot's pose, as the robot link's executor does on every command
// tick (docs/design.md, "The robot link"): the robot is on the path point nearest to its pose
// (position, and heading so that it moves on through a turn in place); the carrot is the
// waypoints of that point's segment within the lookahead past it, the gait that segment's,
// the speed limit that gait's speed scaled by the aggressiveness (half of it at 0, all of it
// at 1). A segment's end hands on to the next segment once the robot is there (within 3 cm
// along the path). Progress along the plan only moves
// forward, so a path that passes near itself is followed in order.
#pragma once

#include <cstddef>
#include <vector>

#include "planning/plan.h"
#include "planning/robot_profile.h"

namespace flatland::planning {

struct FollowStep {
  Gait gait = Gait::kSlowWalk;
  std::vector<RobotState> carrot;  // in W, nearest first
  double speed_limit_m_s = 0;
  bool reached = false;  // within the goal tolerance of the plan's end
};

class PlanFollower {
 public:
  // `plan` must have a waypoint; gaits the robot does not have get speed 0.
  PlanFollower(const Plan& plan, const RobotProfile& robot, double aggressiveness,
               double lookahead_m, double goal_tolerance_m);

  FollowStep step(const RobotState& robot);
  // The path length from where the robot has come to, to the plan's end.
  double remainingM() const { return path_.back().along_m - path_[progress_].along_m; }
  double lengthM() const { return path_.back().along_m; }

 private:
  struct PathPoint {
    RobotState pose;
    size_t segment;
    Gait gait;
    double along_m;  // path length from the start
  };
  double poseDistance(const RobotState& a, const RobotState& b) const;
  // Whether the robot, nearest to the last point of a segment (progress_), is at it.
  bool reachedSegmentEnd(const RobotState& robot) const;
  bool lastOfSegment(size_t i) const {
    return i + 1 == path_.size() || path_[i + 1].segment != path_[i].segment;
  }
  std::vector<PathPoint> path_;
  const RobotProfile& robot_;
  double speed_scale_, lookahead_m_, goal_tolerance_m_;
  size_t progress_ = 0;  // the path point the robot has come to
};

}  // namespace flatland::planning
