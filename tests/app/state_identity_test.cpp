#include "app/state_identity.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace flatland::app {
namespace {

namespace fs = std::filesystem;

class StateIdentityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("flatland_identity_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    config_.source.uri = "synthetic:two_level";
  }
  void TearDown() override { fs::remove_all(dir_); }
  Status check(const AppConfig& config) { return checkStateIdentity(dir_.string(), config); }

  fs::path dir_;
  AppConfig config_;
};

TEST_F(StateIdentityTest, ANewFolderRecordsItsSourceAndTheSameOneResumes) {
  ASSERT_TRUE(check(config_).ok());
  EXPECT_TRUE(fs::exists(dir_ / "identity.json"));
  EXPECT_TRUE(check(config_).ok());
  AppConfig none = config_;
  none.source.uri = "none";  // serving the stored map alone fits any folder
  EXPECT_TRUE(check(none).ok());
}

TEST_F(StateIdentityTest, AnotherSourcePoseSourceOrMappingSectionIsRefusedByName) {
  ASSERT_TRUE(check(config_).ok());
  AppConfig other = config_;
  other.source.uri = "synthetic:flat";
  Status refused = check(other);
  EXPECT_EQ(refused.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(refused.message().find("from source synthetic:two_level, not synthetic:flat"),
            std::string::npos)
      << refused;
  other = config_;
  other.odometry.pose_source = "ground_truth";
  refused = check(other);
  EXPECT_NE(refused.message().find("odometry.pose_source visual, not ground_truth"),
            std::string::npos)
      << refused;
  other = config_;
  other.mapping.cell_size_m = 0.05;
  refused = check(other);
  EXPECT_NE(refused.message().find("mapping.cell_size_m: 0.1)"), std::string::npos) << refused;
}

TEST_F(StateIdentityTest, AnUnreadableIdentityIsAnError) {
  fs::create_directories(dir_);
  std::ofstream(dir_ / "identity.json") << "{not json";
  const Status corrupt = check(config_);
  EXPECT_EQ(corrupt.code(), StatusCode::kDataLoss);
  EXPECT_NE(corrupt.message().find("identity.json"), std::string::npos) << corrupt;
}

}  // namespace
}  // namespace flatland::app
