#include "protocol/pose_proto.h"

#include <Eigen/Geometry>
#include <cmath>

namespace flatland::protocol {

v1::Vec3 toProto(const Eigen::Vector3d& v) {
  v1::Vec3 out;
  out.set_x(v.x());
  out.set_y(v.y());
  out.set_z(v.z());
  return out;
}

v1::PoseMsg toProto(const Pose& pose) {
  v1::PoseMsg out;
  *out.mutable_translation() = toProto(pose.translation());
  const Eigen::Quaterniond& q = pose.rotation();
  out.mutable_rotation()->set_w(q.w());
  out.mutable_rotation()->set_x(q.x());
  out.mutable_rotation()->set_y(q.y());
  out.mutable_rotation()->set_z(q.z());
  return out;
}

Eigen::Vector3d fromProto(const v1::Vec3& v) { return {v.x(), v.y(), v.z()}; }

StatusOr<Eigen::Vector3d> checkedFromProto(const v1::Vec3& v, const std::string& what) {
  const Eigen::Vector3d out = fromProto(v);
  if (!out.allFinite()) return invalidArgument(what + ": not finite");
  return out;
}

StatusOr<Pose> checkedFromProto(const v1::PoseMsg& pose, const std::string& what) {
  ASSIGN_OR_RETURN(const Eigen::Vector3d t,
                   checkedFromProto(pose.translation(), what + ".translation"));
  const auto& r = pose.rotation();
  Eigen::Quaterniond q(r.w(), r.x(), r.y(), r.z());
  if (!q.coeffs().allFinite()) return invalidArgument(what + ".rotation: not finite");
  if (std::abs(q.norm() - 1.0) > 1e-3)
    return invalidArgument(what + ".rotation: not a unit quaternion (norm " +
                           std::to_string(q.norm()) + ")");
  q.normalize();
  return Pose(q, t);
}

}  // namespace flatland::protocol
