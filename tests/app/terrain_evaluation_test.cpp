// The ground label scored against a bare-earth reference: a synthetic terrain with a
// building and trees at UTM-sized coordinates, and the ISPRS filter-test samples.
#include "evaluation/terrain_evaluation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <random>

#include "app/app_config.h"
#include "test_data.h"

namespace flatland::mapping {
namespace {
using evaluation::evaluateTerrain;

namespace fs = std::filesystem;

MappingConfig terrainConfig() {
  const auto config = app::loadAppConfig(testing::sourcePath("config/terrain.yaml"), {});
  EXPECT_TRUE(config.ok()) << config.status();
  return config.ok() ? config->mapping : MappingConfig{};
}

void writePcd(const fs::path& path, const std::vector<Eigen::Vector3f>& points) {
  std::ofstream out(path);
  out << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " << points.size()
      << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << points.size() << "\nDATA ascii\n"
      << std::setprecision(9);
  for (const Eigen::Vector3f& p : points) out << p.x() << " " << p.y() << " " << p.z() << "\n";
}

// 160 m x 160 m of terrain rising 4 degrees along x, one point per m2 with 5 cm of height
// noise, in UTM zone 32U coordinates; a 24 m x 24 m flat roof 7 m up hides the ground under
// it; four stands of trees scatter points 2 to 12 m above the ground they partly hide.
struct Terrain {
  std::vector<Eigen::Vector3f> all, ground;
  size_t roof_points = 0;
};

Terrain syntheticTerrain() {
  const Eigen::Vector3d utm(512000, 5403000, 300);
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0, 0.05);
  std::uniform_real_distribution<double> unit(0, 1);
  const double slope = std::tan(4 * M_PI / 180);
  Terrain t;
  for (int i = 0; i < 160; ++i) {
    for (int j = 0; j < 160; ++j) {
      const double ground_z = slope * i + noise(rng);
      const bool under_roof = i >= 100 && i < 124 && j >= 60 && j < 84;
      const bool in_trees = (i / 20) % 3 == 0 && (j / 20) % 3 == 1 && unit(rng) < 0.5;
      Eigen::Vector3d p = utm + Eigen::Vector3d(i, j, ground_z);
      if (under_roof) {
        p.z() = utm.z() + slope * 112 + 7 + noise(rng);
        ++t.roof_points;
      } else if (in_trees) {
        p.z() += 2 + 10 * unit(rng);
      }
      t.all.push_back(p.cast<float>());
      if (!under_roof && !in_trees) t.ground.push_back(p.cast<float>());
    }
  }
  return t;
}

class TerrainEvaluationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / ("terrain_evaluation_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(TerrainEvaluationTest, SyntheticSlopeIsGroundAndTheRoofAndTreesAreNot) {
  const Terrain terrain = syntheticTerrain();
  writePcd(dir_ / "cloud.pcd", terrain.all);
  writePcd(dir_ / "ground.pcd", terrain.ground);
  const auto e = evaluateTerrain(dir_ / "cloud.pcd", dir_ / "ground.pcd", terrainConfig());
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_EQ(e->points.points(), terrain.all.size());
  EXPECT_EQ(e->reference_ground_points, terrain.ground.size());
  EXPECT_NEAR(e->origin.x(), 512000, 1e-9);
  EXPECT_NEAR(e->origin.y(), 5403000, 1e-9);
  EXPECT_NEAR(e->origin.z(), 300, 0.5);  // the first percentile of heights
  // What is missed lies mostly in cells the slope crosses near a corner: too few points for
  // a plane there.
  EXPECT_GT(e->points.recall(), 0.93);
  EXPECT_GT(e->points.precision(), 0.97);
  // The roof is level but 7 m above its surroundings: the ground wave does not reach it.
  EXPECT_LT(e->points.false_ground, terrain.roof_points / 10);
  EXPECT_GT(e->ground_polygons, 100u);
}

TEST_F(TerrainEvaluationTest, RejectsAReferenceThatIsNotASubsetOfTheCloud) {
  Terrain terrain = syntheticTerrain();
  writePcd(dir_ / "cloud.pcd", terrain.all);
  terrain.ground.push_back(Eigen::Vector3f(1, 2, 3));
  writePcd(dir_ / "ground.pcd", terrain.ground);
  const auto e = evaluateTerrain(dir_ / "cloud.pcd", dir_ / "ground.pcd", terrainConfig());
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(e.status().message().find("1 of"), std::string::npos) << e.status();
  EXPECT_NE(e.status().message().find("not in the cloud"), std::string::npos) << e.status();

  const auto missing = evaluateTerrain(dir_ / "absent.pcd", dir_ / "ground.pcd", terrainConfig());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("absent.pcd"), std::string::npos) << missing.status();
  std::ofstream(dir_ / "corrupt.pcd") << "VERSION 0.7\nFIELDS x y z\n";
  const auto corrupt = evaluateTerrain(dir_ / "corrupt.pcd", dir_ / "ground.pcd", terrainConfig());
  ASSERT_FALSE(corrupt.ok());
  EXPECT_NE(corrupt.status().message().find("corrupt.pcd"), std::string::npos) << corrupt.status();
}

// The ISPRS urban samples (Stuttgart, 1 to 1.5 m point spacing): streets, courtyards and
// gardens between buildings. The rural ones (5x to 7x) have long slopes over 15 degrees and
// breaklines the ground wave does not cross; their figures are in docs/evaluation.md.
TEST(TerrainEvaluationRealDataTest, IsprsUrbanSamplesGroundPrecisionAndRecall) {
  FLATLAND_REQUIRE_DATA();
  const MappingConfig config = terrainConfig();
  for (const char* sample : {"samp12", "samp31", "samp41", "samp42"}) {
    const std::string base = testing::dataPath("clouds/isprs-terrain/") + sample;
    const auto e = evaluateTerrain(base + "-utm.pcd", base + "-utm-ground.pcd", config);
    ASSERT_TRUE(e.ok()) << e.status();
    EXPECT_GT(e->points.precision(), 0.9) << sample;
    EXPECT_GT(e->points.recall(), 0.8) << sample;
    EXPECT_LT(e->points.totalError(), 0.13) << sample;
  }
}

}  // namespace
}  // namespace flatland::mapping
