#include "sensors/synthetic_world.h"

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>

#include "core/config.h"

namespace flatland::sensors {
namespace {

using config::fieldError;

constexpr double kDegToRad = M_PI / 180.0;
constexpr double kGroundSlabThickness_m = 0.1;
constexpr uint16_t kMaxSurfaceId = 65535;

Status requireSize(const std::string& key, const std::vector<double>& v, size_t n) {
  if (v.size() == n) return okStatus();
  return fieldError(key,
                    "needs " + std::to_string(n) + " numbers, got " + std::to_string(v.size()));
}

Rgb8 defaultColor(Label label) {
  switch (label) {
    case Label::kGround:
      return {112, 140, 92};
    case Label::kLevel:
      return {176, 164, 120};
    case Label::kVertical:
      return {156, 112, 100};
    case Label::kStairs:
      return {132, 112, 156};
    default:
      return {128, 128, 128};
  }
}

// The label the JFR 2009 section 5.4 angle rules give a face with normal `n_W`.
Label labelByAngle(const Eigen::Vector3d& n_W) {
  const double angle_deg = std::acos(std::min(1.0, std::abs(n_W.z()))) / kDegToRad;
  if (angle_deg < 15.0) return Label::kLevel;
  if (angle_deg > 75.0) return Label::kVertical;
  return Label::kUnknown;
}

struct BoxBuilder {
  const SurfaceSpec& spec;
  int spec_index;
  std::vector<WorldBox>& boxes;

  // `top_override`/`front_override` replace the angle label of the +z / -x faces.
  void add(const Eigen::Vector3d& center, const Eigen::Matrix3d& R, const Eigen::Vector3d& half,
           std::optional<Label> top_override, std::optional<Label> front_override = {}) {
    WorldBox box;
    box.center_W = center;
    box.R_W_B = R;
    box.half_extent_m = half;
    for (int face = 0; face < 6; ++face) {
      const double sign = face % 2 == 0 ? -1.0 : 1.0;
      box.face_labels[face] = labelByAngle(sign * R.col(face / 2));
    }
    if (top_override) box.face_labels[5] = *top_override;
    if (front_override) box.face_labels[0] = *front_override;
    if (auto label = parseLabel(spec.top_label)) box.face_labels[5] = *label;
    box.texture_scale_m = spec.texture_scale_m;
    box.color = spec.color.size() == 3
                    ? Rgb8{static_cast<uint8_t>(spec.color[0]), static_cast<uint8_t>(spec.color[1]),
                           static_cast<uint8_t>(spec.color[2])}
                    : defaultColor(box.face_labels[5]);
    box.texture_seed = static_cast<uint32_t>(spec_index * 7919 + boxes.size() * 104729 + 17);
    box.spec_index = spec_index;
    boxes.push_back(box);
  }
};

Eigen::Matrix3d yawRotation(double yaw_deg) {
  return Eigen::AngleAxisd(yaw_deg * kDegToRad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

void buildSurface(const SurfaceSpec& s, int index, std::vector<WorldBox>& boxes) {
  BoxBuilder builder{s, index, boxes};
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  if (s.type == "ground") {
    const Eigen::Vector3d lo(s.min[0], s.min[1], -kGroundSlabThickness_m);
    const Eigen::Vector3d hi(s.max[0], s.max[1], 0.0);
    builder.add((lo + hi) / 2, I, (hi - lo) / 2, Label::kGround);
  } else if (s.type == "box" || s.type == "platform" || s.type == "overhang") {
    const Eigen::Vector3d lo(s.min[0], s.min[1], s.min[2]);
    const Eigen::Vector3d hi(s.max[0], s.max[1], s.max[2]);
    builder.add((lo + hi) / 2, yawRotation(s.yaw_deg), (hi - lo) / 2, std::nullopt);
  } else if (s.type == "wall") {
    const Eigen::Vector2d a(s.from[0], s.from[1]), b(s.to[0], s.to[1]);
    const double length = (b - a).norm();
    const double yaw_deg = std::atan2(b.y() - a.y(), b.x() - a.x()) / kDegToRad;
    const Eigen::Vector2d mid = (a + b) / 2;
    builder.add(Eigen::Vector3d(mid.x(), mid.y(), s.height_m / 2), yawRotation(yaw_deg),
                Eigen::Vector3d(length / 2, s.thickness_m / 2, s.height_m / 2), std::nullopt);
  } else if (s.type == "ramp") {
    const Eigen::Vector3d a(s.from[0], s.from[1], s.from[2]), b(s.to[0], s.to[1], s.to[2]);
    const Eigen::Vector3d x = (b - a).normalized();
    const Eigen::Vector3d y = Eigen::Vector3d::UnitZ().cross(x).normalized();
    const Eigen::Vector3d z = x.cross(y);
    Eigen::Matrix3d R;
    R << x, y, z;
    const Eigen::Vector3d center = (a + b) / 2 - z * (s.thickness_m / 2);
    builder.add(center, R, Eigen::Vector3d((b - a).norm() / 2, s.width_m / 2, s.thickness_m / 2),
                std::nullopt);
  } else if (s.type == "stairs") {
    const Eigen::Matrix3d R = yawRotation(s.yaw_deg);
    const Eigen::Vector3d origin(s.origin[0], s.origin[1], s.origin[2]);
    for (int k = 0; k < s.count; ++k) {
      const double top = (k + 1) * s.rise_m;
      const double bottom = s.open_risers ? top - s.thickness_m : 0.0;
      const Eigen::Vector3d local_center((k + 0.5) * s.run_m, 0.0, (top + bottom) / 2);
      const Eigen::Vector3d half(s.run_m / 2, s.width_m / 2, (top - bottom) / 2);
      builder.add(origin + R * local_center, R, half, Label::kStairs,
                  s.open_risers ? std::optional<Label>() : Label::kStairs);
    }
    if (s.landing_riser) {
      // The last rise, in front of the landing: a thin stairs-labelled face.
      constexpr double kRiserDepth_m = 0.01;
      const Eigen::Vector3d local_center(s.count * s.run_m - kRiserDepth_m / 2, 0.0,
                                         (s.count + 0.5) * s.rise_m);
      builder.add(origin + R * local_center, R,
                  Eigen::Vector3d(kRiserDepth_m / 2, s.width_m / 2, s.rise_m / 2), Label::kStairs,
                  Label::kStairs);
    }
  }
}

}  // namespace

Status SurfaceSpec::validate() const {
  RETURN_IF_ERROR(config::requireOneOf(
      "type", type, {"ground", "box", "platform", "overhang", "wall", "ramp", "stairs"}));
  if (!top_label.empty() && !parseLabel(top_label)) {
    return fieldError("top_label", "unknown label '" + top_label + "'");
  }
  if (!color.empty()) {
    if (color.size() != 3) return fieldError("color", "needs [r, g, b]");
    for (int c : color) RETURN_IF_ERROR(config::requireInRange("color", c, 0, 255));
  }
  RETURN_IF_ERROR(config::requirePositive("texture_scale_m", texture_scale_m));
  if (type == "ground") {
    RETURN_IF_ERROR(requireSize("min", min, 2));
    RETURN_IF_ERROR(requireSize("max", max, 2));
  } else if (type == "box" || type == "platform" || type == "overhang") {
    RETURN_IF_ERROR(requireSize("min", min, 3));
    RETURN_IF_ERROR(requireSize("max", max, 3));
  } else if (type == "wall") {
    RETURN_IF_ERROR(requireSize("from", from, 2));
    RETURN_IF_ERROR(requireSize("to", to, 2));
    if (from == to) return fieldError("to", "a wall needs two distinct end points");
    return config::firstError({config::requirePositive("height_m", height_m),
                               config::requirePositive("thickness_m", thickness_m)});
  } else if (type == "ramp") {
    RETURN_IF_ERROR(requireSize("from", from, 3));
    RETURN_IF_ERROR(requireSize("to", to, 3));
    if (std::hypot(to[0] - from[0], to[1] - from[1]) < 1e-6) {
      return fieldError("to", "a ramp must run horizontally from 'from' to 'to'");
    }
    return config::firstError({config::requirePositive("width_m", width_m),
                               config::requirePositive("thickness_m", thickness_m)});
  } else if (type == "stairs") {
    RETURN_IF_ERROR(requireSize("origin", origin, 3));
    return config::firstError({config::requirePositive("rise_m", rise_m),
                               config::requirePositive("run_m", run_m),
                               config::requirePositive("width_m", width_m),
                               config::requireInRange("count", count, 1, 1000),
                               config::requirePositive("thickness_m", thickness_m)});
  }
  for (size_t i = 0; i < min.size(); ++i) {
    if (!(max[i] > min[i])) return fieldError("max", "must exceed min on every axis");
  }
  return okStatus();
}

Status CameraSpec::validate() const {
  PinholeCamera camera{width, height, fx, fy, cx, cy, {}};
  if (Status s = camera.validate(); !s.ok()) return fieldError("fx", s.message());
  return config::firstError({config::requirePositive("rate_hz", rate_hz),
                             config::requirePositive("baseline_m", baseline_m),
                             config::requireInRange("mount_pitch_deg", mount_pitch_deg, -90, 90)});
}

Status TrajectorySpec::validate() const {
  if (waypoints.empty()) return fieldError("waypoints", "needs at least one [x, y, z]");
  for (const auto& w : waypoints) {
    if (w.size() != 3) return fieldError("waypoints", "every waypoint is [x, y, z]");
  }
  if (waypoints.size() == 1 && static_frames <= 0) {
    return fieldError("static_frames", "a single waypoint needs static_frames > 0");
  }
  if (laps != 1 && !closed) return fieldError("laps", "only a closed trajectory goes round");
  return config::firstError({config::requirePositive("speed_m_s", speed_m_s),
                             config::requirePositive("laps", laps),
                             config::requireNonNegative("static_frames", static_frames)});
}

Status WorldSpec::validate() const {
  if (surfaces.empty()) return fieldError("surfaces", "a world needs at least one surface");
  return okStatus();
}

StatusOr<SyntheticWorld> SyntheticWorld::load(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return notFound("synthetic world file '" + path + "' not found (see source.worlds_dir)");
  }
  WorldSpec spec;
  RETURN_IF_ERROR(config::loadConfig(path, {}, spec));
  return fromSpec(std::move(spec));
}

StatusOr<SyntheticWorld> SyntheticWorld::fromSpec(WorldSpec spec) {
  SyntheticWorld world;
  for (size_t i = 0; i < spec.surfaces.size(); ++i) {
    buildSurface(spec.surfaces[i], static_cast<int>(i), world.boxes_);
  }
  if (world.boxes_.size() * 6 >= kMaxSurfaceId) {
    return invalidArgument("world '" + spec.name + "' has too many boxes (" +
                           std::to_string(world.boxes_.size()) + ")");
  }
  for (size_t b = 0; b < world.boxes_.size(); ++b) {
    world.boxes_[b].first_surface_id = static_cast<uint16_t>(1 + 6 * b);
  }
  world.spec_ = std::move(spec);
  return world;
}

PinholeCamera SyntheticWorld::camera() const {
  const CameraSpec& c = spec_.camera;
  return PinholeCamera{c.width, c.height, c.fx, c.fy, c.cx, c.cy, {}};
}

Pose SyntheticWorld::T_B_C() const {
  // Camera axes (x right, y down, z forward) in the base frame (x forward, z up), then the
  // downward pitch about the base's y axis.
  Eigen::Matrix3d R_B_C_level;
  R_B_C_level << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const Eigen::Matrix3d pitch =
      Eigen::AngleAxisd(spec_.camera.mount_pitch_deg * kDegToRad, Eigen::Vector3d::UnitY())
          .toRotationMatrix();
  return Pose(pitch * R_B_C_level,
              Eigen::Vector3d(spec_.camera.mount_x_m, 0, spec_.camera.mount_height_m));
}

Label SyntheticWorld::labelOfSurface(uint16_t surface_id) const {
  if (surface_id == 0) return Label::kNone;
  const size_t box = (surface_id - 1) / 6;
  if (box >= boxes_.size()) return Label::kNone;
  return boxes_[box].face_labels[(surface_id - 1) % 6];
}

}  // namespace flatland::sensors
