#include "app/sim_body.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "planning/execution_cost.h"

namespace flatland::app {
namespace {

constexpr double kCarrotReachM = 0.25;  // a carrot point this near is passed: aim at the next
constexpr double kAtPointM = 0.02;      // a carrot's end this near is where the body is
constexpr double kTurnFirstRad = 0.6;   // a heading error over this: turn in place first
constexpr double kClearanceM = 0.01;    // over the surface it stands on
constexpr double kBehindCos = -0.5;     // more than 120 degrees off a carrot's heading: behind
constexpr double kSettleRateMS = 0.1;   // the legs lift or lower the body at least this fast

double wrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// Where the vertical line at (x, y) enters `box` from above and leaves it below, if it does.
std::optional<std::pair<double, double>> verticalHit(const sensors::WorldBox& box, double x,
                                                     double y) {
  // The line p(t) = (x, y, 0) + t (0, 0, 1) in the box's frame: slabs along each axis.
  const Eigen::Vector3d origin = box.R_W_B.transpose() * (Eigen::Vector3d(x, y, 0) - box.center_W);
  const Eigen::Vector3d direction = box.R_W_B.transpose() * Eigen::Vector3d::UnitZ();
  double t_low = -std::numeric_limits<double>::infinity();
  double t_high = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    const double h = box.half_extent_m[a];
    if (std::abs(direction[a]) < 1e-12) {
      if (std::abs(origin[a]) > h) return std::nullopt;
      continue;
    }
    double t0 = (-h - origin[a]) / direction[a], t1 = (h - origin[a]) / direction[a];
    if (t0 > t1) std::swap(t0, t1);
    t_low = std::max(t_low, t0);
    t_high = std::min(t_high, t1);
    if (t_low > t_high) return std::nullopt;
  }
  return std::make_pair(t_high, t_low);  // top z, bottom z (t is z along the line)
}

}  // namespace

SimBody::SimBody(const sensors::SyntheticWorld& world, const planning::RobotProfile& robot,
                 const Pose& start_T_W_B)
    : world_(world), robot_(robot) {
  const Eigen::Vector3d t = start_T_W_B.translation();
  const Eigen::Vector3d forward = start_T_W_B.rotation() * Eigen::Vector3d::UnitX();
  state_.theta_rad = std::atan2(forward.y(), forward.x());
  state_.position_W = {t.x(), t.y(),
                       surfaceBelow(t.x(), t.y(), t.z() + robot.max_step_m).value_or(t.z())};
  carried_z_m_ = state_.position_W.z();
  carry(std::numeric_limits<double>::infinity(), 1);
}

Pose SimBody::T_W_B() const {
  // Nose up is a negative turn about the base's y axis.
  const Eigen::Quaterniond rotation =
      Eigen::AngleAxisd(state_.theta_rad, Eigen::Vector3d::UnitZ()) *
      Eigen::AngleAxisd(-pitch_rad_, Eigen::Vector3d::UnitY());
  return Pose(rotation, {state_.position_W.x(), state_.position_W.y(), carried_z_m_});
}

void SimBody::carry(double rate_m_s, double dt_s) {
  constexpr int kFootholds = 5;  // along the body's length, rear to front
  // A foothold bears on a surface within a stair rise of the one under the centre (a body on a
  // flight spans a rise either way); over the side of a flight it bears nothing.
  const double reach_m = robot_.max_stair_rise_m;
  const double half_l = robot_.length_m / 2;
  const double c = std::cos(state_.theta_rad), s = std::sin(state_.theta_rad);
  const double z_m = state_.position_W.z();
  double sum_m = 0;
  int bearing = 0;
  std::optional<std::pair<double, double>> rear, front;  // (u, z) of the outermost bearing
  for (int k = 0; k < kFootholds; ++k) {
    const double u = -half_l + 2 * half_l * k / (kFootholds - 1);
    const std::optional<double> z =
        surfaceBelow(state_.position_W.x() + c * u, state_.position_W.y() + s * u, z_m + reach_m);
    if (!z || *z < z_m - reach_m) continue;
    sum_m += *z;
    ++bearing;
    if (!rear) rear = {u, *z};
    front = {u, *z};
  }
  const double mean_m = bearing > 0 ? sum_m / bearing : z_m;
  const double slope_rad =
      rear && front->first > rear->first
          ? std::atan2(front->second - rear->second, front->first - rear->first)
          : 0.0;
  const double max_m = rate_m_s * dt_s;
  carried_z_m_ += std::clamp(mean_m - carried_z_m_, -max_m, max_m);
  const double max_rad = max_m / half_l;
  pitch_rad_ += std::clamp(slope_rad - pitch_rad_, -max_rad, max_rad);
}

std::optional<double> SimBody::surfaceBelow(double x, double y, double z_max) const {
  std::optional<double> best;
  for (const sensors::WorldBox& box : world_.boxes()) {
    const auto hit = verticalHit(box, x, y);
    if (!hit || hit->first > z_max) continue;
    if (!best || hit->first > *best) best = hit->first;
  }
  return best;
}

bool SimBody::occupied(double x, double y, double z_low, double z_high) const {
  for (const sensors::WorldBox& box : world_.boxes()) {
    const auto hit = verticalHit(box, x, y);
    if (hit && hit->first > z_low && hit->second < z_high) return true;
  }
  return false;
}

bool SimBody::blocked(double x, double y, double theta, double z, double rise_m,
                      bool climbing) const {
  const double c = std::cos(theta), s = std::sin(theta);
  const double half_l = robot_.length_m / 2, half_w = robot_.width_m / 2;
  for (double u : {-half_l, 0.0, half_l}) {
    // On a flight the body pitches with it (up or down it): its ends reach one more rise, as
    // the planner's climbing footprint does.
    const double reach_m = climbing ? rise_m * (1 + std::abs(u) / half_l) : rise_m;
    for (double v : {-half_w, 0.0, half_w}) {
      const double px = x + c * u - s * v, py = y + s * u + c * v;
      // Above what the legs can step onto, up to the body's height, must be free.
      if (occupied(px, py, z + reach_m + kClearanceM, z + reach_m - rise_m + robot_.height_m))
        return true;
    }
  }
  return false;
}

bool SimBody::step(const SimCommand& command, double dt_s) {
  if (dt_s <= 0) return true;
  const planning::GaitProfile* gait = robot_.find(command.gait);
  if (command.stop || command.carrot_W.empty() || !gait) {
    carry(kSettleRateMS, dt_s);  // standing: the legs settle it
    return true;
  }
  // The first carrot point out of reach, or the carrot's end: reached, the body turns to its
  // heading.
  const planning::RobotState* target = &command.carrot_W.back();
  for (const planning::RobotState& p : command.carrot_W) {
    if ((p.position_W.head<2>() - state_.position_W.head<2>()).norm() > kCarrotReachM) {
      target = &p;
      break;
    }
  }
  const Eigen::Vector2d to_target = target->position_W.head<2>() - state_.position_W.head<2>();
  const double speed_m_s = std::min(command.speed_limit_m_s, gait->speed_m_s);
  const bool at_target = speed_m_s <= 0 || to_target.norm() <= kAtPointM;
  const double bearing = std::atan2(to_target.y(), to_target.x());
  // A carrot point that lies well behind its own heading is walked to backwards (the cusp of
  // a Reeds-Shepp curve).
  const bool backwards = !at_target && std::cos(bearing - target->theta_rad) < kBehindCos;
  const double aim = at_target ? target->theta_rad : backwards ? bearing + M_PI : bearing;
  const double error = wrapAngle(aim - state_.theta_rad);
  const double max_turn = gait->turn_rate_rad_s * dt_s;
  const double theta = wrapAngle(state_.theta_rad + std::clamp(error, -max_turn, max_turn));
  double distance = 0;
  if (!at_target && std::abs(error) <= kTurnFirstRad)
    distance = (backwards ? -1 : 1) * std::min(speed_m_s * dt_s, to_target.norm());
  const bool climbing = planning::climbs(*gait);  // as the planner's climbing gaits
  const double rise_m = climbing ? robot_.max_stair_rise_m : robot_.max_step_m;
  const double x = state_.position_W.x() + distance * std::cos(theta);
  const double y = state_.position_W.y() + distance * std::sin(theta);
  const std::optional<double> z = surfaceBelow(x, y, state_.position_W.z() + rise_m);
  // No surface, a drop deeper than a step, or something in the way.
  if (!z || *z < state_.position_W.z() - rise_m || blocked(x, y, theta, *z, rise_m, climbing)) {
    if (!was_blocked_) ++collisions_;
    was_blocked_ = true;
    carry(std::max(gait->speed_m_s, kSettleRateMS), dt_s);
    return false;
  }
  was_blocked_ = false;
  state_.position_W = {x, y, *z};
  state_.theta_rad = theta;
  carry(std::max(gait->speed_m_s, kSettleRateMS), dt_s);
  return true;
}

}  // namespace flatland::app
