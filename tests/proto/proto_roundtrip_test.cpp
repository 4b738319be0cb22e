#include <gtest/gtest.h>

#include "flatland/v1/flatland.pb.h"

namespace flatland {
namespace {

template <typename Message>
Message roundTrip(const Message& in) {
  std::string bytes;
  EXPECT_TRUE(in.SerializeToString(&bytes));
  Message out;
  EXPECT_TRUE(out.ParseFromString(bytes));
  return out;
}

TEST(ProtoTest, ServerEnvelopeRoundTrips) {
  v1::ServerMessage msg;
  msg.mutable_header()->set_seq(42);
  msg.mutable_header()->set_sent_unix_us(1765500000000000);
  auto* delta = msg.mutable_map_delta();
  delta->set_from_version(3);
  delta->set_to_version(9);
  auto* chunk = delta->add_chunks();
  chunk->set_kind(v1::GeometryChunk::KIND_POLYGON_MESH);
  auto* block = chunk->mutable_block();
  block->set_x(-5);
  block->set_y(7);
  block->set_z(-1);
  chunk->set_cell_mask(std::string("\x01\x00\x00\x00\x00\x00\x00\x80", 8));
  chunk->set_data(std::string("\x00\x01\x02\xff", 4));
  const auto out = roundTrip(msg);
  ASSERT_EQ(out.body_case(), v1::ServerMessage::kMapDelta);
  EXPECT_EQ(out.header().seq(), 42u);
  EXPECT_EQ(out.map_delta().to_version(), 9u);
  EXPECT_EQ(out.map_delta().chunks(0).block().x(), -5);
  EXPECT_EQ(out.map_delta().chunks(0).cell_mask(),
            std::string("\x01\x00\x00\x00\x00\x00\x00\x80", 8));
  EXPECT_EQ(out.map_delta().chunks(0).data(), std::string("\x00\x01\x02\xff", 4));
}

TEST(ProtoTest, EveryServerBodyRoundTrips) {
  v1::ServerMessage hello;
  hello.mutable_hello()->set_protocol("flatland.v1");
  hello.mutable_hello()->mutable_limits()->set_max_message_bytes(1 << 20);
  EXPECT_EQ(roundTrip(hello).hello().limits().max_message_bytes(), 1u << 20);

  v1::ServerMessage state;
  state.mutable_robot_state()->mutable_t_w_b()->mutable_translation()->set_x(1.5);
  state.mutable_robot_state()->set_stopped(true);
  EXPECT_DOUBLE_EQ(roundTrip(state).robot_state().t_w_b().translation().x(), 1.5);

  v1::ServerMessage plan;
  auto* seg = plan.mutable_plan()->add_segments();
  seg->set_gait(v1::GAIT_STAIR_CLIMB);
  seg->set_terrain(v1::LABEL_STAIRS);
  (*seg->mutable_cost_breakdown())["roll"] = 0.25;
  auto* wp = seg->add_waypoints();
  wp->set_theta(1.0);
  const auto plan_out = roundTrip(plan);
  EXPECT_EQ(plan_out.plan().segments(0).gait(), v1::GAIT_STAIR_CLIMB);
  EXPECT_DOUBLE_EQ(plan_out.plan().segments(0).cost_breakdown().at("roll"), 0.25);

  v1::ServerMessage stats;
  auto* stage = stats.mutable_stats()->add_stages();
  stage->set_stage("mapper");
  stage->set_p95_ms(3.5);
  EXPECT_EQ(roundTrip(stats).stats().stages(0).stage(), "mapper");

  v1::ServerMessage error;
  error.mutable_error()->set_code(v1::Error::CODE_PERMISSION_DENIED);
  EXPECT_EQ(roundTrip(error).error().code(), v1::Error::CODE_PERMISSION_DENIED);
}

TEST(ProtoTest, ClientEnvelopeRoundTrips) {
  v1::ClientMessage sub;
  sub.mutable_subscribe()->set_budget_bytes_per_s(16000);
  sub.mutable_subscribe()->set_view_mode(v1::VIEW_MODE_HYBRID);
  sub.mutable_subscribe()->set_have_version(12);
  const auto sub_out = roundTrip(sub);
  EXPECT_EQ(sub_out.subscribe().view_mode(), v1::VIEW_MODE_HYBRID);
  EXPECT_EQ(sub_out.subscribe().have_version(), 12u);

  v1::ClientMessage teleop;
  teleop.mutable_teleop()->set_control_token("secret");
  teleop.mutable_teleop()->set_direction_rad(0.5);
  EXPECT_EQ(roundTrip(teleop).teleop().intent_case(), v1::TeleopCommand::kDirectionRad);

  v1::ClientMessage plan;
  plan.mutable_plan_request()->mutable_goal()->set_z(2.0);
  EXPECT_FALSE(roundTrip(plan).plan_request().has_goal_theta());
  plan.mutable_plan_request()->set_goal_theta(0.0);
  EXPECT_TRUE(roundTrip(plan).plan_request().has_goal_theta());
}

TEST(ProtoTest, MalformedBytesAreRejected) {
  v1::ClientMessage msg;
  EXPECT_FALSE(msg.ParseFromString(std::string("\x0a\xff\xff\xff\xff\xff", 6)));  // truncated
  EXPECT_FALSE(msg.ParseFromString(std::string("\xff\xff", 2)));
}

TEST(ProtoTest, UnknownEnumValuesArePreserved) {
  v1::ClientMessage msg;
  msg.mutable_subscribe()->set_view_mode(static_cast<v1::ViewMode>(77));
  EXPECT_EQ(static_cast<int>(roundTrip(msg).subscribe().view_mode()), 77);
  EXPECT_FALSE(v1::ViewMode_IsValid(77));
}

}  // namespace
}  // namespace flatland
