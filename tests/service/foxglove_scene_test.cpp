#include "service/internal/foxglove_scene.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <gtest/gtest.h>
#include <openssl/evp.h>

#include <cstring>

#include "core/label.h"

namespace flatland::service::internal {
namespace {

const google::protobuf::Timestamp kStamp = foxgloveTime(std::chrono::system_clock::now());

protocol::WirePolygon polygon(uint32_t id, Label label, std::vector<Eigen::Vector3f> vertices) {
  return {id, label, std::move(vertices)};
}

std::string decodeBase64(const std::string& text) {
  std::string out(text.size() / 4 * 3, '\0');
  const int n = EVP_DecodeBlock(reinterpret_cast<unsigned char*>(out.data()),
                                reinterpret_cast<const unsigned char*>(text.data()),
                                static_cast<int>(text.size()));
  EXPECT_GE(n, 0);
  const size_t padding = text.ends_with("==") ? 2 : text.ends_with("=") ? 1 : 0;
  out.resize(static_cast<size_t>(std::max(n, 0)) - padding);
  return out;
}

TEST(FoxgloveSceneTest, ABlockIsOneTriangleListPerLabelEachPolygonFannedFromItsFirstVertex) {
  protocol::CellContent a, b;
  a.key = {0, 0, 0};
  a.polygons.push_back(polygon(7, Label::kGround, {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}));
  a.polygons.push_back(polygon(9, Label::kVertical, {{0, 0, 0}, {0, 1, 0}, {0, 1, 1}}));
  b.key = {1, 0, 0};
  b.polygons.push_back(
      polygon(12, Label::kGround, {{2, 0, 0}, {3, 0, 0}, {3.5f, 0.5f, 0}, {3, 1, 0}, {2, 1, 0}}));
  const foxglove::SceneEntity e = foxgloveBlockEntity({0, 0, 0}, {a, b}, 41, kStamp);
  EXPECT_EQ(e.id(), "block/0,0,0");
  EXPECT_EQ(e.frame_id(), "map");
  ASSERT_EQ(e.metadata_size(), 3);
  EXPECT_EQ(e.metadata(0).key(), "map_version");
  EXPECT_EQ(e.metadata(0).value(), "41");
  EXPECT_EQ(e.metadata(1).key(), "ground polygon ids");
  EXPECT_EQ(e.metadata(1).value(), "7,12");
  EXPECT_EQ(e.metadata(2).key(), "vertical polygon ids");
  EXPECT_EQ(e.metadata(2).value(), "9");

  ASSERT_EQ(e.triangles_size(), 2);
  const foxglove::TriangleListPrimitive& ground = e.triangles(0);
  EXPECT_EQ(ground.points_size(), 4 + 5);  // each vertex once
  // The square's two triangles, then the pentagon's three, each from the polygon's first.
  const std::vector<uint32_t> indices = {0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7, 4, 7, 8};
  EXPECT_EQ(std::vector<uint32_t>(ground.indices().begin(), ground.indices().end()), indices);
  EXPECT_FLOAT_EQ(ground.points(6).x(), 3.5f);
  EXPECT_FLOAT_EQ(ground.points(6).y(), 0.5f);
  const Rgb8 green = labelColor(Label::kGround);
  EXPECT_DOUBLE_EQ(ground.color().g(), green.g / 255.0);
  EXPECT_DOUBLE_EQ(ground.color().a(), 1.0);
  EXPECT_DOUBLE_EQ(ground.pose().orientation().w(), 1.0);
  EXPECT_EQ(e.triangles(1).indices_size(), 3);
  EXPECT_DOUBLE_EQ(e.triangles(1).color().r(), labelColor(Label::kVertical).r / 255.0);
}

TEST(FoxgloveSceneTest, TheSurfelCloudPacksEachPointInSixteenBytes) {
  protocol::CellContent cell;
  cell.points.push_back({{1.5f, -2.25f, 0.125f}, {10, 20, 30}, Label::kGround});
  cell.points.push_back({{-4, 5, 6}, {200, 100, 0}, Label::kLevel});
  const foxglove::PointCloud cloud = foxgloveSurfelCloud({cell}, kStamp);
  EXPECT_EQ(cloud.point_stride(), 16u);
  ASSERT_EQ(cloud.data().size(), 32u);
  ASSERT_EQ(cloud.fields_size(), 7);
  EXPECT_EQ(cloud.fields(2).name(), "z");
  EXPECT_EQ(cloud.fields(2).offset(), 8u);
  EXPECT_EQ(cloud.fields(2).type(), foxglove::PackedElementField::FLOAT32);
  EXPECT_EQ(cloud.fields(4).name(), "green");
  EXPECT_EQ(cloud.fields(4).offset(), 13u);
  float xyz[3];
  std::memcpy(xyz, cloud.data().data() + 16, 12);
  EXPECT_EQ(xyz[0], -4.f);
  EXPECT_EQ(xyz[2], 6.f);
  EXPECT_EQ(static_cast<uint8_t>(cloud.data()[12]), 10);
  EXPECT_EQ(static_cast<uint8_t>(cloud.data()[16 + 12]), 200);
  EXPECT_EQ(static_cast<uint8_t>(cloud.data()[16 + 15]), 255);
}

TEST(FoxgloveSceneTest, APlanIsALineStripPerSegmentInItsGaitsColourAndNoPlanDeletesIt) {
  v1::Plan plan;
  plan.set_plan_id(5);
  for (const v1::Gait gait : {v1::GAIT_SLOW_WALK, v1::GAIT_STAIR_CLIMB}) {
    v1::PlanSegment* segment = plan.add_segments();
    segment->set_gait(gait);
    for (int i = 0; i < 3; ++i) {
      v1::Waypoint* w = segment->add_waypoints();
      w->set_x(i);
      w->set_z(0.1 * i);
    }
  }
  const foxglove::SceneUpdate update = foxglovePlanUpdate(&plan, kStamp);
  ASSERT_EQ(update.entities_size(), 1);
  const foxglove::SceneEntity& e = update.entities(0);
  EXPECT_EQ(e.id(), "plan");
  ASSERT_EQ(e.lines_size(), 2);
  EXPECT_EQ(e.lines(0).type(), foxglove::LinePrimitive::LINE_STRIP);
  EXPECT_EQ(e.lines(1).points_size(), 3);
  EXPECT_DOUBLE_EQ(e.lines(1).points(2).z(), 0.2);
  EXPECT_DOUBLE_EQ(e.lines(1).color().r(), 1.0);  // stair climb: 0xff40c0
  EXPECT_DOUBLE_EQ(e.lines(1).color().g(), 0x40 / 255.0);
  EXPECT_DOUBLE_EQ(e.lines(0).color().b(), 1.0);  // slow walk: 0x3070ff

  const foxglove::SceneUpdate none = foxglovePlanUpdate(nullptr, kStamp);
  EXPECT_EQ(none.entities_size(), 0);
  ASSERT_EQ(none.deletions_size(), 1);
  EXPECT_EQ(none.deletions(0).id(), "plan");
  EXPECT_EQ(none.deletions(0).type(), foxglove::SceneEntityDeletion::MATCHING_ID);
}

TEST(FoxgloveSceneTest, TheRobotTransformIsMapToBaseLink) {
  v1::PoseMsg T_W_B;
  T_W_B.mutable_translation()->set_x(1);
  T_W_B.mutable_translation()->set_z(0.3);
  T_W_B.mutable_rotation()->set_w(std::sqrt(0.5));
  T_W_B.mutable_rotation()->set_z(std::sqrt(0.5));
  const foxglove::FrameTransform t = foxgloveRobotTransform(T_W_B, kStamp);
  EXPECT_EQ(t.parent_frame_id(), "map");
  EXPECT_EQ(t.child_frame_id(), "base_link");
  EXPECT_DOUBLE_EQ(t.translation().z(), 0.3);
  EXPECT_DOUBLE_EQ(t.rotation().z(), std::sqrt(0.5));
  EXPECT_DOUBLE_EQ(t.rotation().w(), std::sqrt(0.5));
  EXPECT_EQ(t.timestamp().seconds(), kStamp.seconds());
}

TEST(FoxgloveSceneTest, TheSchemaHoldsTheTypeAndEveryFileItImportsBeforeIt) {
  google::protobuf::FileDescriptorSet set;
  ASSERT_TRUE(set.ParseFromString(
      decodeBase64(foxgloveSchemaBase64(*foxglove::SceneUpdate::descriptor()))));
  std::vector<std::string> names;
  for (const auto& file : set.file()) names.push_back(file.name());
  EXPECT_EQ(names.back(), "foxglove/scene.proto");
  // A fresh pool, as a client has, builds every file from the set alone, in its order.
  google::protobuf::DescriptorPool pool;
  for (const auto& file : set.file()) ASSERT_NE(pool.BuildFile(file), nullptr) << file.name();
  const google::protobuf::Descriptor* update = pool.FindMessageTypeByName("foxglove.SceneUpdate");
  ASSERT_NE(update, nullptr);
  EXPECT_NE(update->FindFieldByName("entities"), nullptr);
  EXPECT_NE(pool.FindMessageTypeByName("google.protobuf.Timestamp"), nullptr);
}

}  // namespace
}  // namespace flatland::service::internal
