#include "app/planner_service.h"

#include <gtest/gtest.h>

#include <future>

#include "test_data.h"

namespace flatland::app {
namespace {

using planning::TerrainPolygon;

// A level ground rectangle.
TerrainPolygon ground(uint64_t id, double x0, double y0, double x1, double y1) {
  const std::vector<Eigen::Vector3d> corners = {{x0, y0, 0}, {x1, y0, 0}, {x1, y1, 0}, {x0, y1, 0}};
  return {id, Label::kGround,
          *ConvexPolygon::fromPoints(Plane::throughPoint(Eigen::Vector3d::UnitZ(), corners[0]),
                                     corners)};
}

// Ground from x = -1 to 6 m, |y| < 1 m, with holes of 0.4 x 0.3 m at x = 0 and x = 3: the
// ground under the robot, which its cameras never see.
PlannerService::Terrain groundWithHoles() {
  auto terrain = std::make_shared<std::vector<TerrainPolygon>>();
  uint64_t id = 1;
  double x = -1;
  for (const double hole : {0.0, 3.0}) {
    terrain->push_back(ground(id++, x, -1, hole - 0.2, 1));
    terrain->push_back(ground(id++, hole - 0.2, -1, hole + 0.2, -0.15));
    terrain->push_back(ground(id++, hole - 0.2, 0.15, hole + 0.2, 1));
    x = hole + 0.2;
  }
  terrain->push_back(ground(id++, x, -1, 6, 1));
  return terrain;
}

class PlannerServiceTest : public ::testing::Test {
 protected:
  PlannerServiceTest()
      : service_(*planning::loadRobotProfile(testing::sourcePath("config/robots/rhex.yaml")),
                 planning::PlanningConfig{}, registry_) {
    service_.start();
  }

  StatusOr<planning::Plan> plan(const Eigen::Vector3d& start_W) {
    planning::PlanRequest request;
    request.start = {start_W, 0};
    request.goal_W = {5, 0, 0};
    std::promise<StatusOr<planning::Plan>> done;
    auto result = done.get_future();
    const Status queued = service_.submit(
        request, [&](StatusOr<planning::Plan> plan) { done.set_value(std::move(plan)); });
    if (!queued.ok()) return queued;
    return result.get();
  }

  int64_t decompositions() const {
    const auto summaries = registry_.histogramSummaries("terrain_decompose_ms");
    return summaries.empty() ? 0 : summaries.front().second.count;
  }

  metrics::Registry registry_;
  PlannerService service_;
};

TEST_F(PlannerServiceTest, DecomposesWhenTheMapChangesOrTheRobotLeavesTheKnownGround) {
  EXPECT_EQ(plan({0, 0, 0}).status().code(), StatusCode::kFailedPrecondition) << "no map yet";
  service_.setTerrain(groundWithHoles(), 1);
  // Standing in the first hole: only its footprint makes the start known ground.
  service_.setRobotPose(Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 0)), 0);
  auto first = plan({0, 0, 0});
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_TRUE(first->reached_goal);
  EXPECT_EQ(decompositions(), 1);
  // A step on, still on its footprint: the terrain as decomposed serves.
  service_.setRobotPose(Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.15, 0, 0)), 0);
  ASSERT_TRUE(plan({0.15, 0, 0}).ok());
  EXPECT_EQ(decompositions(), 1);
  // Off every known surface (the second hole): decomposed again with the new footprint.
  service_.setRobotPose(Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(3, 0, 0)), 0);
  auto third = plan({3, 0, 0});
  ASSERT_TRUE(third.ok()) << third.status();
  EXPECT_TRUE(third->reached_goal);
  EXPECT_EQ(decompositions(), 2);
  // A new map version: decomposed again.
  service_.setTerrain(groundWithHoles(), 2);
  ASSERT_TRUE(plan({3, 0, 0}).ok());
  EXPECT_EQ(decompositions(), 3);
}

TEST_F(PlannerServiceTest, APitchedBodyLaysNoFootprint) {
  service_.setTerrain(groundWithHoles(), 1);
  service_.setRobotPose(Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 0)), 0);
  ASSERT_TRUE(plan({0, 0, 0}).ok());
  EXPECT_EQ(decompositions(), 1);
  // In the second hole pitched 20 degrees, as across two treads of a flight: a level footprint
  // there would be a floor where there is none, so none is added to decompose.
  const Eigen::Quaterniond pitched(Eigen::AngleAxisd(-20 * M_PI / 180, Eigen::Vector3d::UnitY()));
  service_.setRobotPose(Pose(pitched, Eigen::Vector3d(3, 0, 0.1)), 1);
  ASSERT_TRUE(plan({3, 0, 0}).ok());
  EXPECT_EQ(decompositions(), 1);
  // Level there, it is.
  service_.setRobotPose(Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(3, 0, 0)), 2);
  ASSERT_TRUE(plan({3, 0, 0}).ok());
  EXPECT_EQ(decompositions(), 2);
}

// Ground to x = 6 m around a 1.2 m square the camera of a robot standing in its middle cannot
// see (its nearest ground seen 0.61 m away, as `flat`'s camera mount gives).
PlannerService::Terrain groundSeenFromTheStart() {
  auto terrain = std::make_shared<std::vector<TerrainPolygon>>();
  terrain->push_back(ground(1, -2, -2, -0.6, 2));
  terrain->push_back(ground(2, 0.6, -2, 6, 2));
  terrain->push_back(ground(3, -0.6, -2, 0.6, -0.6));
  terrain->push_back(ground(4, -0.6, 0.6, 0.6, 2));
  return terrain;
}

TEST_F(PlannerServiceTest, TheFirstPlanLeavesTheGroundTheCameraCouldNotSeeAroundTheStart) {
  service_.setTerrain(groundSeenFromTheStart(), 1);
  service_.setRobotPose(Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 0)), 0);
  // Only its footprint known where it stands: a moat of unseen ground all round.
  auto enclosed = plan({0, 0, 0});
  ASSERT_TRUE(enclosed.ok()) << enclosed.status();
  EXPECT_FALSE(enclosed->reached_goal);

  service_.setUnseenStartRadius(0.61);
  service_.setTerrain(groundSeenFromTheStart(), 2);
  auto free = plan({0, 0, 0});
  ASSERT_TRUE(free.ok()) << free.status();
  EXPECT_TRUE(free->reached_goal);
}

}  // namespace
}  // namespace flatland::app
