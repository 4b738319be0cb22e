#include "service/internal/foxglove_scene.h"

#include <google/protobuf/descriptor.pb.h>
#include <openssl/evp.h>

#include <cstring>
#include <map>
#include <set>

#include "core/label.h"

namespace flatland::service::internal {
namespace {

foxglove::Color color(uint32_t rgb, double alpha = 1.0) {
  foxglove::Color c;
  c.set_r(((rgb >> 16) & 0xff) / 255.0);
  c.set_g(((rgb >> 8) & 0xff) / 255.0);
  c.set_b((rgb & 0xff) / 255.0);
  c.set_a(alpha);
  return c;
}

foxglove::Color color(Rgb8 rgb) { return color((rgb.r << 16) | (rgb.g << 8) | rgb.b); }

// The UI's gait colours (web/src/protocol.js).
uint32_t gaitColor(v1::Gait gait) {
  switch (gait) {
    case v1::GAIT_FAST_WALK:
      return 0x00d0ff;
    case v1::GAIT_SLOW_WALK:
      return 0x3070ff;
    case v1::GAIT_STAIR_CLIMB:
      return 0xff40c0;
    case v1::GAIT_OBSTACLE_CLIMB:
      return 0xff8000;
    default:
      return 0xffffff;
  }
}

void setIdentity(foxglove::Pose* pose) {
  pose->mutable_position();
  pose->mutable_orientation()->set_w(1);
}

// An entity in "map" at `stamp`, shown until replaced or deleted.
foxglove::SceneEntity entity(std::string id, const google::protobuf::Timestamp& stamp) {
  foxglove::SceneEntity e;
  *e.mutable_timestamp() = stamp;
  e.set_frame_id(kFoxgloveMapFrame);
  e.set_id(std::move(id));
  e.mutable_lifetime();
  return e;
}

void addMetadata(foxglove::SceneEntity& e, std::string key, std::string value) {
  foxglove::KeyValuePair* pair = e.add_metadata();
  pair->set_key(std::move(key));
  pair->set_value(std::move(value));
}

std::string base64(const std::string& bytes) {
  std::string out(4 * ((bytes.size() + 2) / 3) + 1, '\0');
  const int n = EVP_EncodeBlock(reinterpret_cast<unsigned char*>(out.data()),
                                reinterpret_cast<const unsigned char*>(bytes.data()),
                                static_cast<int>(bytes.size()));
  out.resize(static_cast<size_t>(n));
  return out;
}

// `file` after every file it imports, each once.
void addFile(const google::protobuf::FileDescriptor& file, std::set<std::string>& added,
             google::protobuf::FileDescriptorSet& set) {
  if (!added.insert(file.name()).second) return;
  for (int i = 0; i < file.dependency_count(); ++i) addFile(*file.dependency(i), added, set);
  file.CopyTo(set.add_file());
}

}  // namespace

google::protobuf::Timestamp foxgloveTime(std::chrono::system_clock::time_point time) {
  const auto ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(time.time_since_epoch()).count();
  google::protobuf::Timestamp stamp;
  stamp.set_seconds(ns / 1'000'000'000);
  stamp.set_nanos(static_cast<int32_t>(ns % 1'000'000'000));
  return stamp;
}

std::string foxgloveBlockId(const CellKey& block) {
  return "block/" + std::to_string(block.x) + "," + std::to_string(block.y) + "," +
         std::to_string(block.z);
}

foxglove::SceneEntity foxgloveBlockEntity(const CellKey& block,
                                          const std::vector<protocol::CellContent>& cells,
                                          uint64_t map_version,
                                          const google::protobuf::Timestamp& stamp) {
  foxglove::SceneEntity e = entity(foxgloveBlockId(block), stamp);
  addMetadata(e, "map_version", std::to_string(map_version));
  std::map<Label, std::vector<const protocol::WirePolygon*>> by_label;
  for (const protocol::CellContent& cell : cells)
    for (const protocol::WirePolygon& polygon : cell.polygons)
      if (polygon.vertices_W.size() >= 3) by_label[polygon.label].push_back(&polygon);
  for (const auto& [label, polygons] : by_label) {
    foxglove::TriangleListPrimitive* triangles = e.add_triangles();
    setIdentity(triangles->mutable_pose());
    *triangles->mutable_color() = color(labelColor(label));
    std::string ids;
    for (const protocol::WirePolygon* polygon : polygons) {
      const auto first = static_cast<uint32_t>(triangles->points_size());
      for (const Eigen::Vector3f& v : polygon->vertices_W) {
        foxglove::Point3* p = triangles->add_points();
        p->set_x(v.x());
        p->set_y(v.y());
        p->set_z(v.z());
      }
      for (uint32_t i = 1; i + 1 < polygon->vertices_W.size(); ++i) {
        triangles->add_indices(first);
        triangles->add_indices(first + i);
        triangles->add_indices(first + i + 1);
      }
      if (!ids.empty()) ids += ',';
      ids += std::to_string(polygon->id);
    }
    addMetadata(e, std::string(labelName(label)) + " polygon ids", std::move(ids));
  }
  return e;
}

foxglove::PointCloud foxgloveSurfelCloud(const std::vector<protocol::CellContent>& cells,
                                         const google::protobuf::Timestamp& stamp) {
  constexpr uint32_t kStride = 16;
  foxglove::PointCloud cloud;
  *cloud.mutable_timestamp() = stamp;
  cloud.set_frame_id(kFoxgloveMapFrame);
  setIdentity(cloud.mutable_pose());
  cloud.set_point_stride(kStride);
  const auto field = [&](const char* name, uint32_t offset,
                         foxglove::PackedElementField::NumericType type) {
    foxglove::PackedElementField* f = cloud.add_fields();
    f->set_name(name);
    f->set_offset(offset);
    f->set_type(type);
  };
  field("x", 0, foxglove::PackedElementField::FLOAT32);
  field("y", 4, foxglove::PackedElementField::FLOAT32);
  field("z", 8, foxglove::PackedElementField::FLOAT32);
  field("red", 12, foxglove::PackedElementField::UINT8);
  field("green", 13, foxglove::PackedElementField::UINT8);
  field("blue", 14, foxglove::PackedElementField::UINT8);
  field("alpha", 15, foxglove::PackedElementField::UINT8);
  size_t count = 0;
  for (const protocol::CellContent& cell : cells) count += cell.points.size();
  std::string* data = cloud.mutable_data();
  data->resize(count * kStride);
  char* out = data->data();
  for (const protocol::CellContent& cell : cells) {
    for (const protocol::WirePoint& point : cell.points) {
      std::memcpy(out, point.position_W.data(), 12);  // little-endian float32 x, y, z
      const uint8_t rgba[4] = {point.color.r, point.color.g, point.color.b, 255};
      std::memcpy(out + 12, rgba, 4);
      out += kStride;
    }
  }
  return cloud;
}

foxglove::FrameTransform foxgloveRobotTransform(const v1::PoseMsg& T_W_B,
                                                const google::protobuf::Timestamp& stamp) {
  foxglove::FrameTransform transform;
  *transform.mutable_timestamp() = stamp;
  transform.set_parent_frame_id(kFoxgloveMapFrame);
  transform.set_child_frame_id(kFoxgloveRobotFrame);
  transform.mutable_translation()->set_x(T_W_B.translation().x());
  transform.mutable_translation()->set_y(T_W_B.translation().y());
  transform.mutable_translation()->set_z(T_W_B.translation().z());
  const v1::Quaternion& q = T_W_B.rotation();
  foxglove::Quaternion* r = transform.mutable_rotation();
  r->set_x(q.x());
  r->set_y(q.y());
  r->set_z(q.z());
  r->set_w(q.w());
  return transform;
}

foxglove::SceneUpdate foxglovePlanUpdate(const v1::Plan* plan,
                                         const google::protobuf::Timestamp& stamp) {
  foxglove::SceneUpdate update;
  if (!plan || plan->segments_size() == 0) {
    foxglove::SceneEntityDeletion* deletion = update.add_deletions();
    *deletion->mutable_timestamp() = stamp;
    deletion->set_type(foxglove::SceneEntityDeletion::MATCHING_ID);
    deletion->set_id("plan");
    return update;
  }
  foxglove::SceneEntity* e = update.add_entities();
  *e = entity("plan", stamp);
  addMetadata(*e, "plan_id", std::to_string(plan->plan_id()));
  addMetadata(*e, "map_version", std::to_string(plan->map_version()));
  for (const v1::PlanSegment& segment : plan->segments()) {
    foxglove::LinePrimitive* line = e->add_lines();
    line->set_type(foxglove::LinePrimitive::LINE_STRIP);
    setIdentity(line->mutable_pose());
    line->set_thickness(4);
    line->set_scale_invariant(true);  // pixels, at any zoom
    *line->mutable_color() = color(gaitColor(segment.gait()));
    for (const v1::Waypoint& w : segment.waypoints()) {
      foxglove::Point3* p = line->add_points();
      p->set_x(w.x());
      p->set_y(w.y());
      p->set_z(w.z());
    }
  }
  return update;
}

foxglove::CompressedImage foxgloveCameraImage(const v1::CameraImage& image,
                                              const google::protobuf::Timestamp& stamp) {
  foxglove::CompressedImage out;
  *out.mutable_timestamp() = stamp;
  out.set_frame_id(kFoxgloveCameraFrame);
  out.set_data(image.jpeg());
  out.set_format("jpeg");
  return out;
}

std::string foxgloveSchemaBase64(const google::protobuf::Descriptor& message) {
  google::protobuf::FileDescriptorSet set;
  std::set<std::string> added;
  addFile(*message.file(), added, set);
  return base64(set.SerializeAsString());
}

}  // namespace flatland::service::internal
