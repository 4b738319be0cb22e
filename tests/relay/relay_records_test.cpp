// What the relay tier puts into NATS, without NATS: plan jobs and replies, and the relay's
// copy of a map built from block records and heads.
#include <gtest/gtest.h>

#include <limits>

#include "flatland/nats/v1/relay.pb.h"
#include "relay/plan_job.h"
#include "relay/relay_config.h"
#include "relay/replicated_map.h"

namespace flatland::relay {
namespace {

planning::Plan twoSegmentPlan() {
  planning::Plan plan;
  plan.reached_goal = true;
  plan.planner = "multi_region";
  plan.cost = 3.5;
  plan.expansions = 42;
  plan.planning_ms = 12.5;
  for (int s = 0; s < 2; ++s) {
    planning::PlanSegment& segment = plan.segments.emplace_back();
    segment.gait = s == 0 ? planning::Gait::kFastWalk : planning::Gait::kSlowWalk;
    segment.terrain = s == 0 ? Label::kGround : Label::kStairs;
    segment.cost = 1.5 + s;
    segment.length_m = 2.0 + s;
    segment.features[3] = 0.25 * (s + 1);
    segment.waypoints = {{{1.0 * s, 0, 0}, 0.1}, {{s + 1.0, 0.5, 0.2 * s}, 0.2}};
  }
  return plan;
}

TEST(PlanJobTest, APlanAndItsRequestComeThroughAsTheyWere) {
  planning::PlanRequest request;
  request.start = {{1, 2, 0.1}, 0.3};
  request.goal_W = {4, 5, 0};
  request.aggressiveness = 0.8;
  request.goal_tolerance_m = 0.2;
  auto back = planRequestOf(planJobOf(request), std::nullopt);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->start.position_W, request.start.position_W);
  EXPECT_EQ(back->goal_W, request.goal_W);
  EXPECT_FALSE(back->direction);
  EXPECT_EQ(back->aggressiveness, 0.8);
  // The server plans from its own, newer estimate.
  const planning::RobotState own{{1.5, 2, 0.1}, 0.4};
  EXPECT_EQ(planRequestOf(planJobOf(request), own)->start.position_W, own.position_W);

  request.direction = Eigen::Vector2d(0, 2);
  back = planRequestOf(planJobOf(request), std::nullopt);
  ASSERT_TRUE(back.ok() && back->direction);
  EXPECT_EQ(*back->direction, Eigen::Vector2d(0, 1));
  EXPECT_FALSE(back->line_origin_W);
  request.line_origin_W = Eigen::Vector2d(-1, 3);
  back = planRequestOf(planJobOf(request), std::nullopt);
  ASSERT_TRUE(back.ok() && back->line_origin_W);
  EXPECT_EQ(*back->line_origin_W, Eigen::Vector2d(-1, 3));

  const planning::Plan plan = twoSegmentPlan();
  auto outcome = planOutcomeOf(planReplyOf(plan));
  ASSERT_TRUE(outcome.ok()) << outcome.status();
  EXPECT_TRUE(outcome->reached_goal);
  EXPECT_EQ(outcome->planner, plan.planner);
  EXPECT_EQ(outcome->expansions, plan.expansions);
  ASSERT_EQ(outcome->segments.size(), 2u);
  for (size_t s = 0; s < 2; ++s) {
    EXPECT_EQ(outcome->segments[s].gait, plan.segments[s].gait);
    EXPECT_EQ(outcome->segments[s].terrain, plan.segments[s].terrain);
    EXPECT_EQ(outcome->segments[s].features, plan.segments[s].features);
    ASSERT_EQ(outcome->segments[s].waypoints.size(), 2u);
    EXPECT_EQ(outcome->segments[s].waypoints[1].position_W,
              plan.segments[s].waypoints[1].position_W);
  }
  // A failure keeps its kind and message.
  const auto failed = planOutcomeOf(planReplyOf(Status(StatusCode::kNotFound, "no path")));
  EXPECT_EQ(failed.status().code(), StatusCode::kNotFound);
  EXPECT_EQ(failed.status().message(), "no path");
}

TEST(PlanJobTest, BadNumbersFromTheNetworkAreRefusedByName) {
  planning::PlanRequest request;
  request.goal_W = {1, 0, 0};
  nats::v1::PlanJob job = planJobOf(request);
  job.set_aggressiveness(1.5);
  EXPECT_NE(planRequestOf(job, std::nullopt).status().message().find("aggressiveness"),
            std::string::npos);
  job = planJobOf(request);
  job.mutable_goal()->set_y(std::nan(""));
  EXPECT_NE(planRequestOf(job, std::nullopt).status().message().find("goal"), std::string::npos);
  job = planJobOf(request);
  job.set_follow_direction(true);  // a zero direction
  EXPECT_NE(planRequestOf(job, std::nullopt).status().message().find("direction"),
            std::string::npos);
  job = planJobOf(request);
  job.set_follow_direction(true);
  job.set_direction_x(1);
  job.mutable_line_origin()->set_x(std::numeric_limits<double>::infinity());
  EXPECT_NE(planRequestOf(job, std::nullopt).status().message().find("line_origin"),
            std::string::npos);
  job = planJobOf(request);
  job.set_goal_tolerance_m(0);
  EXPECT_EQ(planRequestOf(job, std::nullopt).status().code(), StatusCode::kInvalidArgument);
  nats::v1::PlanReply reply;
  reply.set_error_code(99);
  EXPECT_EQ(planOutcomeOf(reply).status().code(), StatusCode::kInternal);
}

std::string head(uint64_t version, double cell_size_m = 0.1, uint32_t block_cells = 8) {
  nats::v1::MapHead head;
  head.set_map_version(version);
  head.set_cell_size_m(cell_size_m);
  head.set_block_cells(block_cells);
  return head.SerializeAsString();
}

std::string block(uint64_t version, v1::ViewMode mode, int x, int polygons) {
  nats::v1::BlockRecord record;
  record.set_map_version(version);
  record.set_mode(mode);
  record.mutable_block()->set_x(x);
  v1::GeometryChunk* chunk = record.add_chunks();
  chunk->set_polygon_count(static_cast<uint32_t>(polygons));
  nats::v1::EmptyCell* empty = record.add_empty_cells();
  empty->mutable_cell()->set_x(8 * x + 1);
  empty->set_hidden_since(version);
  return record.SerializeAsString();
}

TEST(ReplicatedMapTest, ServesTheVersionOfTheNewestHeadAndEachBlockAsRecorded) {
  ReplicatedMap map({});
  EXPECT_FALSE(map.hasHead());
  ASSERT_TRUE(map.apply("a.schematic.0.0.0", block(3, v1::VIEW_MODE_SCHEMATIC, 0, 5)).ok());
  ASSERT_TRUE(map.apply("a.schematic.1.0.0", block(4, v1::VIEW_MODE_SCHEMATIC, 1, 7)).ok());
  EXPECT_EQ(map.version(), 0u) << "no head: no version to serve";
  ASSERT_TRUE(map.apply("a.head", head(4, 0.2, 4)).ok());
  EXPECT_TRUE(map.hasHead());
  EXPECT_EQ(map.version(), 4u);
  EXPECT_EQ(map.cellSizeM(), 0.2);
  EXPECT_EQ(map.config().chunk_block_cells, 4);
  EXPECT_EQ(map.changedBlocks(0).blocks.size(), 2u);
  ASSERT_EQ(map.changedBlocks(3).blocks.size(), 1u);
  EXPECT_EQ(map.changedBlocks(3).blocks[0], (CellKey{1, 0, 0}));

  auto b = map.block({1, 0, 0}, v1::VIEW_MODE_SCHEMATIC);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ((*b)->polygons, 7u);
  ASSERT_EQ((*b)->empty_cells.size(), 1u);
  EXPECT_EQ((*b)->empty_cells[0], (std::pair<CellKey, uint64_t>{{9, 0, 0}, 4}));
  EXPECT_TRUE((*map.block({1, 0, 0}, v1::VIEW_MODE_HYBRID))->chunks.empty());
  EXPECT_TRUE((*map.block({5, 0, 0}, v1::VIEW_MODE_SCHEMATIC))->chunks.empty());

  // An older head (a bucket being caught up) does not take the version back.
  ASSERT_TRUE(map.apply("a.head", head(2, 0.2, 4)).ok());
  EXPECT_EQ(map.version(), 4u);
}

TEST(ReplicatedMapTest, RecordsThatDoNotParseOrChangeTheCellsAreRefused) {
  ReplicatedMap map({});
  EXPECT_EQ(map.apply("a.head", "not a head at all").code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(map.apply("a.head", head(1, 0)).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(map.apply("a.hybrid.0.0.0", block(1, v1::VIEW_MODE_UNSPECIFIED, 0, 1)).code(),
            StatusCode::kInvalidArgument);
  ASSERT_TRUE(map.apply("a.head", head(1, 0.1, 8)).ok());
  const Status changed = map.apply("a.head", head(2, 0.05, 8));
  EXPECT_EQ(changed.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(changed.message().find("restart the relay"), std::string::npos);
  EXPECT_EQ(map.version(), 1u);
}

TEST(RelayConfigTest, RobotIdsAndUrlsAreChecked) {
  RelayConfig config;
  EXPECT_TRUE(config.validate().ok());
  config.robot_id = "alpha.beta";  // a dot would split the NATS key
  EXPECT_FALSE(config.validate().ok());
  config.robot_id = "alpha-1_B";
  config.nats_url = "http://127.0.0.1:4222";
  EXPECT_FALSE(config.validate().ok());
  config.nats_url = "nats://127.0.0.1:4222";
  EXPECT_TRUE(config.validate().ok());
  EXPECT_EQ(blockKey("alpha", v1::VIEW_MODE_HYBRID, -1, 2, 0), "alpha.hybrid.-1.2.0");
  EXPECT_EQ(headKey("alpha"), "alpha.head");
}

}  // namespace
}  // namespace flatland::relay
