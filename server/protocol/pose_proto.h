// Poses and vectors between core types and the wire's PoseMsg / Vec3.
#pragma once

#include <Eigen/Core>
#include <string>

#include "core/pose.h"
#include "core/status.h"
#include "flatland/v1/flatland.pb.h"

namespace flatland::protocol {

v1::Vec3 toProto(const Eigen::Vector3d& v);
v1::PoseMsg toProto(const Pose& pose);
Eigen::Vector3d fromProto(const v1::Vec3& v);
// InvalidArgument naming `what` when a value is not finite or the rotation is not a unit
// quaternion (within 1e-3; it is normalised).
StatusOr<Eigen::Vector3d> checkedFromProto(const v1::Vec3& v, const std::string& what);
StatusOr<Pose> checkedFromProto(const v1::PoseMsg& pose, const std::string& what);

}  // namespace flatland::protocol
