// Teleop commands as the UI's joystick sends them, for tests that drive a robot.
#pragma once

#include <string>

#include "flatland/v1/flatland.pb.h"

namespace flatland::testing {

// The joystick held at `direction_rad` (in the robot's frame) at full deflection.
inline v1::TeleopCommand joystick(const std::string& control_token, double direction_rad,
                                  double aggressiveness) {
  v1::TeleopCommand command;
  command.set_control_token(control_token);
  command.set_aggressiveness(aggressiveness);
  command.set_direction_rad(direction_rad);
  command.set_speed(1.0);
  return command;
}

}  // namespace flatland::testing
