// Synthetic worlds: YAML descriptions (config/worlds/NAME.yaml) of ground planes, boxes,
// walls, ramps, stair flights, platforms and overhangs, a robot trajectory and the camera
// mount, turned into oriented boxes with a ground-truth label per face. Everything is in
// the world frame W (z up, metres); the ground is z = 0.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/label.h"
#include "core/pose.h"
#include "core/status.h"
#include "sensors/camera.h"

namespace flatland::sensors {

// One entry of a world's `surfaces:` list. Which keys apply depends on `type`.
struct SurfaceSpec {
  std::string type;            // ground | box | platform | overhang | wall | ramp | stairs
  std::vector<double> min;     // ground, box, platform, overhang: [x, y, z] (ground: [x, y])
  std::vector<double> max;     // ... opposite corner
  std::vector<double> from;    // wall: [x, y]; ramp: bottom edge centre [x, y, z]
  std::vector<double> to;      // wall: [x, y]; ramp: top edge centre [x, y, z]
  std::vector<double> origin;  // stairs: centre of the bottom front edge [x, y, z]
  double yaw_deg = 0;          // box: rotation about z; stairs: climbing direction
  double height_m = 2.5;       // wall
  double thickness_m = 0.1;    // wall, ramp slab, open-riser tread
  double width_m = 1.0;        // ramp, stairs
  double rise_m = 0.17;        // stairs: step height
  double run_m = 0.3;          // stairs: tread depth
  int count = 6;               // stairs: number of steps
  bool open_risers = false;    // stairs: thin treads instead of solid steps
  bool landing_riser = false;  // stairs: one more rise, up to a landing that follows the flight
  std::string top_label;       // override for upward faces (e.g. "ground"); empty = by type
  double texture_scale_m = 0.15;
  std::vector<int> color = {};  // [r, g, b]; empty = by label

  template <typename F>
  void fields(F& f) {
    f("type", type);
    f("min", min);
    f("max", max);
    f("from", from);
    f("to", to);
    f("origin", origin);
    f("yaw_deg", yaw_deg);
    f("height_m", height_m);
    f("thickness_m", thickness_m);
    f("width_m", width_m);
    f("rise_m", rise_m);
    f("run_m", run_m);
    f("count", count);
    f("open_risers", open_risers);
    f("landing_riser", landing_riser);
    f("top_label", top_label);
    f("texture_scale_m", texture_scale_m);
    f("color", color);
  }
  Status validate() const;
};

struct CameraSpec {
  int width = 640, height = 480;
  double fx = 525, fy = 525, cx = 319.5, cy = 239.5;
  double rate_hz = 30;
  double baseline_m = 0.12;
  double mount_height_m = 0.6;  // camera above the base origin
  double mount_x_m = 0.1;       // camera ahead of the base origin
  double mount_pitch_deg = 25;  // looking down

  template <typename F>
  void fields(F& f) {
    f("width", width);
    f("height", height);
    f("fx", fx);
    f("fy", fy);
    f("cx", cx);
    f("cy", cy);
    f("rate_hz", rate_hz);
    f("baseline_m", baseline_m);
    f("mount_height_m", mount_height_m);
    f("mount_x_m", mount_x_m);
    f("mount_pitch_deg", mount_pitch_deg);
  }
  Status validate() const;
};

struct TrajectorySpec {
  // [x, y, z] positions of the robot base; the base heads along the path (yaw only).
  std::vector<std::vector<double>> waypoints;
  double speed_m_s = 0.5;
  bool closed = false;        // return to the first waypoint (loops)
  int laps = 1;               // closed: how many times round
  int static_frames = 0;      // with one waypoint: how many frames to stand still
  double static_yaw_deg = 0;  // heading when standing still

  template <typename F>
  void fields(F& f) {
    f("waypoints", waypoints);
    f("speed_m_s", speed_m_s);
    f("closed", closed);
    f("laps", laps);
    f("static_frames", static_frames);
    f("static_yaw_deg", static_yaw_deg);
  }
  Status validate() const;
};

struct WorldSpec {
  std::string name;
  std::string description;
  CameraSpec camera;
  TrajectorySpec trajectory;
  std::vector<SurfaceSpec> surfaces;

  template <typename F>
  void fields(F& f) {
    f("name", name);
    f("description", description);
    f("camera", camera);
    f("trajectory", trajectory);
    f("surfaces", surfaces);
  }
  Status validate() const;
};

// An oriented box; faces are numbered 0..5 = -x, +x, -y, +y, -z, +z of the box axes.
struct WorldBox {
  Eigen::Vector3d center_W;
  Eigen::Matrix3d R_W_B;  // columns: the box axes in W
  Eigen::Vector3d half_extent_m;
  std::array<Label, 6> face_labels;
  uint16_t first_surface_id = 1;  // face f has surface id first_surface_id + f
  double texture_scale_m = 0.15;
  Rgb8 color;
  uint32_t texture_seed = 0;
  int spec_index = 0;  // which SurfaceSpec it came from
};

class SyntheticWorld {
 public:
  // Reads and checks a world file; errors name the file, line and key.
  static StatusOr<SyntheticWorld> load(const std::string& path);
  static StatusOr<SyntheticWorld> fromSpec(WorldSpec spec);

  const WorldSpec& spec() const { return spec_; }
  const std::vector<WorldBox>& boxes() const { return boxes_; }
  // The camera of the rendered images (the left one for stereo).
  PinholeCamera camera() const;
  // Camera in the robot base frame B (x forward, z up): T_B_C.
  Pose T_B_C() const;
  // Surface id -> label (index 0 = none).
  Label labelOfSurface(uint16_t surface_id) const;

 private:
  WorldSpec spec_;
  std::vector<WorldBox> boxes_;
};

}  // namespace flatland::sensors
