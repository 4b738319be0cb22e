#include "planning/plan_follower.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/check.h"

namespace flatland::planning {
namespace {

// How far a heading error counts as, when finding where the robot is on the path: a turn in
// place's waypoints share a position and differ only in heading.
constexpr double kHeadingWeightMPerRad = 0.25;
// A segment's end is reached this near along the path: the next gait starts where the plan
// starts it (a walk off a flight's top only once the body is on the landing), not half a
// waypoint spacing early. The robot drives to the carrot's last point closer than this.
constexpr double kSegmentEndReachM = 0.03;

}  // namespace

// Horizontal: a waypoint's height is the surface under the robot's centre, the robot's the
// base's over all its feet, and on a flight the two differ by up to a rise, more than the
// waypoints' spacing. Heights tell apart only levels more than a rise apart.
double PlanFollower::poseDistance(const RobotState& a, const RobotState& b) const {
  const double turn =
      std::atan2(std::sin(a.theta_rad - b.theta_rad), std::cos(a.theta_rad - b.theta_rad));
  const double level_m =
      std::max(0.0, std::abs(a.position_W.z() - b.position_W.z()) - robot_.max_stair_rise_m);
  return (a.position_W - b.position_W).head<2>().norm() + level_m +
         kHeadingWeightMPerRad * std::abs(turn);
}

PlanFollower::PlanFollower(const Plan& plan, const RobotProfile& robot, double aggressiveness,
                           double lookahead_m, double goal_tolerance_m)
    : robot_(robot),
      speed_scale_(0.5 + 0.5 * std::clamp(aggressiveness, 0.0, 1.0)),
      lookahead_m_(lookahead_m),
      goal_tolerance_m_(goal_tolerance_m) {
  for (size_t k = 0; k < plan.segments.size(); ++k) {
    for (const RobotState& w : plan.segments[k].waypoints) {
      const double along = path_.empty() ? 0
                                         : path_.back().along_m +
                                               (w.position_W - path_.back().pose.position_W).norm();
      path_.push_back({w, k, plan.segments[k].gait, along});
    }
  }
  FLATLAND_CHECK(!path_.empty(), "a plan to follow has a waypoint");
}

FollowStep PlanFollower::step(const RobotState& robot) {
  // The nearest path point from where the robot has come to, searched as far ahead as the
  // lookahead plus the robot's distance from that point (so a path that comes back near
  // itself later is not jumped to).
  const double window_m = lookahead_m_ + poseDistance(path_[progress_].pose, robot);
  double best = std::numeric_limits<double>::infinity();
  size_t nearest = progress_;
  for (size_t i = progress_; i < path_.size(); ++i) {
    if (path_[i].along_m - path_[progress_].along_m > window_m) break;
    const double d = poseDistance(path_[i].pose, robot);
    if (d < best) {
      best = d;
      nearest = i;
    }
  }
  progress_ = nearest;
  if (lastOfSegment(progress_) && progress_ + 1 < path_.size() && reachedSegmentEnd(robot))
    ++progress_;
  FollowStep step;
  const PathPoint& here = path_[progress_];
  step.gait = here.gait;
  const GaitProfile* gait = robot_.find(here.gait);
  step.speed_limit_m_s = gait ? gait->speed_m_s * speed_scale_ : 0;
  step.reached = (path_.back().pose.position_W - robot.position_W).norm() <= goal_tolerance_m_ &&
                 path_.back().along_m - here.along_m <= goal_tolerance_m_;
  for (size_t i = progress_; !lastOfSegment(i); ++i) {
    step.carrot.push_back(path_[i + 1].pose);
    if (path_[i + 1].along_m - here.along_m >= lookahead_m_) break;
  }
  if (step.carrot.empty()) step.carrot.push_back(here.pose);  // a segment's or the plan's end
  return step;
}

bool PlanFollower::reachedSegmentEnd(const RobotState& robot) const {
  const PathPoint& end = path_[progress_];
  // A turn in place ends where it started: the nearest point by heading is its end.
  if (progress_ == 0 || path_[progress_ - 1].segment != end.segment) return true;
  const Eigen::Vector2d last_step =
      (end.pose.position_W - path_[progress_ - 1].pose.position_W).head<2>();
  if (last_step.norm() < 1e-6) return true;
  return (end.pose.position_W - robot.position_W).head<2>().dot(last_step.normalized()) <=
         kSegmentEndReachM;
}

}  // namespace flatland::planning
