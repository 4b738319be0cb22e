// The simulated robot's body (docs/design.md, "The simulated robot"): kinematic, per gait, on
// a synthetic world's true surfaces. It turns towards the command's carrot at the gait's turn
// rate and walks at its speed limit (backwards to a carrot that faces away; a carrot that ends
// at the body: it turns to the end's heading, as in a turn in place); it stands on the highest
// surface it can step onto (the robot's max_step_m, or max_stair_rise_m in a climbing gait,
// stair or obstacle, as the planner has it, up or down; climbing, its ends pitch by one more
// rise), and anything else in the volume its
// footprint and height sweep stops it: the move is refused and counted as a collision, never passed
// through. Its legs carry the body: the base rides at the mean height of the footholds along
// its length that bear (a surface within a stair rise of the centre's) and pitches with the slope
// between the outermost two, moving there no faster than the gait's speed (a camera on it rises up
// a flight as on a ramp, not a tread at a time).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "core/pose.h"
#include "planning/plan.h"
#include "planning/robot_profile.h"
#include "sensors/synthetic_world.h"

namespace flatland::app {

struct SimCommand {
  bool stop = true;
  planning::Gait gait = planning::Gait::kSlowWalk;
  std::vector<planning::RobotState> carrot_W;  // nearest first
  double speed_limit_m_s = 0;
};

class SimBody {
 public:
  // Stands at `start`'s x, y and heading, on the surface under it.
  SimBody(const sensors::SyntheticWorld& world, const planning::RobotProfile& robot,
          const Pose& start_T_W_B);

  // Moves for `dt_s` under `command`; false when a collision stopped it.
  bool step(const SimCommand& command, double dt_s);

  // The base as the legs carry it, x forward and z up.
  Pose T_W_B() const;
  const planning::RobotState& state() const { return state_; }
  int64_t collisions() const { return collisions_; }

 private:
  // The highest surface at (x, y) no higher than `z_max`, if any.
  std::optional<double> surfaceBelow(double x, double y, double z_max) const;
  // Whether something occupies the column at (x, y) between z_low and z_high.
  bool occupied(double x, double y, double z_low, double z_high) const;
  // Whether the body at (x, y, heading theta) standing at `z` would overlap something; a
  // climbing body pitches with the flight.
  bool blocked(double x, double y, double theta, double z, double rise_m, bool climbing) const;
  // Moves the carried base towards the mean height and slope of the footholds that bear, at
  // `rate_m_s`.
  void carry(double rate_m_s, double dt_s);

  const sensors::SyntheticWorld& world_;
  const planning::RobotProfile& robot_;
  planning::RobotState state_;  // its surface under the base centre
  double carried_z_m_ = 0, pitch_rad_ = 0;
  int64_t collisions_ = 0;
  bool was_blocked_ = false;
};

}  // namespace flatland::app
