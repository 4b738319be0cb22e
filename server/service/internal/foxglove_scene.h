// The messages of the server's Foxglove endpoint (docs/protocol.md, "Foxglove"), built from the
// map's blocks, the robot state, the latest plan and the camera view. Everything is in frame
// "map" (W); the robot is frame "base_link" (B).
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "core/cell_key.h"
#include "flatland/v1/flatland.pb.h"
#include "foxglove/compressed_image.pb.h"
#include "foxglove/frame_transform.pb.h"
#include "foxglove/point_cloud.pb.h"
#include "foxglove/scene.pb.h"
#include "protocol/geometry_codec.h"

namespace flatland::service::internal {

inline constexpr char kFoxgloveMapFrame[] = "map";
inline constexpr char kFoxgloveRobotFrame[] = "base_link";
inline constexpr char kFoxgloveCameraFrame[] = "camera";

google::protobuf::Timestamp foxgloveTime(std::chrono::system_clock::time_point time);

// A map block's entity ("block/X,Y,Z"): per label shown, one triangle list in the label's
// colour, each polygon's vertices once and its triangles fanned from its first vertex, in the
// order of the metadata "<label> polygon ids". Metadata also names the map version.
std::string foxgloveBlockId(const CellKey& block);
foxglove::SceneEntity foxgloveBlockEntity(const CellKey& block,
                                          const std::vector<protocol::CellContent>& cells,
                                          uint64_t map_version,
                                          const google::protobuf::Timestamp& stamp);

// Every point of `cells` as x, y, z (float32) and red, green, blue, alpha (uint8), 16 bytes
// apart.
foxglove::PointCloud foxgloveSurfelCloud(const std::vector<protocol::CellContent>& cells,
                                         const google::protobuf::Timestamp& stamp);

// T_W_B as the transform from "map" to "base_link".
foxglove::FrameTransform foxgloveRobotTransform(const v1::PoseMsg& T_W_B,
                                                const google::protobuf::Timestamp& stamp);

// The entity "plan": one line strip per segment in its gait's colour (a partial plan's too);
// with no plan or one without segments, the entity's deletion.
foxglove::SceneUpdate foxglovePlanUpdate(const v1::Plan* plan,
                                         const google::protobuf::Timestamp& stamp);

foxglove::CompressedImage foxgloveCameraImage(const v1::CameraImage& image,
                                              const google::protobuf::Timestamp& stamp);

// The schema a Foxglove client decodes `message`'s type with: the base64 of a
// google.protobuf.FileDescriptorSet holding its file and every file that one imports.
std::string foxgloveSchemaBase64(const google::protobuf::Descriptor& message);

}  // namespace flatland::service::internal
