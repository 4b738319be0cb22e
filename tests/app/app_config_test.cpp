#include "app/app_config.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/config.h"

namespace flatland::app {
namespace {

const std::string kDefaultYaml = std::string(FLATLAND_SOURCE_DIR) + "/config/default.yaml";

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Every key path of `expected` must exist in `actual`.
void expectSameKeys(const YAML::Node& expected, const YAML::Node& actual, const std::string& path) {
  if (!expected.IsMap()) return;
  ASSERT_TRUE(actual.IsMap()) << path << " is not a section in default.yaml";
  for (const auto& item : expected) {
    const std::string key = item.first.as<std::string>();
    const std::string full = path.empty() ? key : path + "." + key;
    ASSERT_TRUE(actual[key]) << "default.yaml lacks " << full;
    expectSameKeys(item.second, actual[key], full);
  }
}

TEST(AppConfigTest, DefaultYamlLoadsAndMatchesCodeDefaults) {
  const auto loaded = loadAppConfig(kDefaultYaml, {});
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(config::toYaml(*loaded), config::toYaml(AppConfig{}))
      << "config/default.yaml and the config structs' defaults disagree";
}

TEST(AppConfigTest, DefaultYamlDocumentsEveryKey) {
  expectSameKeys(YAML::Load(config::toYaml(AppConfig{})), YAML::LoadFile(kDefaultYaml), "");
}

TEST(AppConfigTest, PaperDefaults) {
  const AppConfig c;
  EXPECT_EQ(c.mapping.n_min, 5);
  EXPECT_EQ(c.mapping.n_poly, 1);
  EXPECT_DOUBLE_EQ(c.mapping.merge_angle_deg, 15);
  EXPECT_DOUBLE_EQ(c.mapping.merge_distance_m, 0.02);
  EXPECT_DOUBLE_EQ(c.mapping.labels.stairs_search_radius_m, 0.2);
  EXPECT_DOUBLE_EQ(c.mapping.labels.vertical_min_angle_deg, 75);
  EXPECT_DOUBLE_EQ(c.odometry.keyframe_translation_m, 0.1);
  EXPECT_DOUBLE_EQ(c.odometry.keyframe_rotation_rad, 0.1);
  EXPECT_DOUBLE_EQ(c.odometry.icp_alpha, 0.5);
}

TEST(AppConfigTest, MisspeltKeyNamesFileLineAndSuggestion) {
  std::string text = readFile(kDefaultYaml);
  const size_t at = text.find("  merge_angle_deg:");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 18, "  merge_angel_deg:");
  const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
  const auto path = std::filesystem::temp_directory_path() / "flatland_misspelt.yaml";
  std::ofstream(path) << text;
  const auto loaded = loadAppConfig(path.string(), {});
  ASSERT_FALSE(loaded.ok());
  EXPECT_EQ(
      loaded.status().message(),
      path.string() + ":" + std::to_string(line) +
          ": unknown key 'mapping.merge_angel_deg' (did you mean 'mapping.merge_angle_deg'?)");
  std::filesystem::remove(path);
}

TEST(AppConfigTest, OverridesAndValidationThroughTheRealFile) {
  const auto ok = loadAppConfig(kDefaultYaml, {"mapping.cell_size_m=0.05", "stereo.block_size=7"});
  ASSERT_TRUE(ok.ok()) << ok.status();
  EXPECT_DOUBLE_EQ(ok->mapping.cell_size_m, 0.05);
  EXPECT_EQ(ok->stereo.block_size, 7);

  const auto bad = loadAppConfig(kDefaultYaml, {"stereo.num_disparities=100"});
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().message(),
            "--set stereo.num_disparities=100: stereo.num_disparities: must be a positive "
            "multiple of 16, got 100");

  // A lattice finer than the point code carries is named with its remedy; Draco carries it.
  const auto fine = loadAppConfig(kDefaultYaml, {"streaming.position_quantisation_m=0.001"});
  ASSERT_FALSE(fine.ok());
  EXPECT_NE(fine.status().message().find("streaming.point_codec: lattice takes at most 64 steps"),
            std::string::npos)
      << fine.status();
  EXPECT_NE(fine.status().message().find("got 100"), std::string::npos) << fine.status();
  EXPECT_TRUE(loadAppConfig(kDefaultYaml, {"streaming.position_quantisation_m=0.001",
                                           "streaming.point_codec=draco"})
                  .ok());

  const auto missing = loadAppConfig("/nonexistent/flatland.yaml", {});
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
}

TEST(AppConfigTest, EveryValidatorRejectsABadValue) {
  for (const char* bad :
       {"mapping.cell_size_m=-0.1", "mapping.n_poly=0", "mapping.labels.level_max_angle_deg=80",
        "mapping.hybrid.polygon_labels=[grass]", "mapping.hybrid.point_cell_size_m=0.01",
        "odometry.icp_alpha=1.5", "odometry.detector=sift", "loop_closure.min_inliers=2",
        "planning.cost_weights=[1,2]", "streaming.draco_compression_level=11",
        "streaming.point_codec=png", "service.port=70000", "source.uri=nocolon",
        "synthetic_noise.imu_rate_hz=0", "stereo.block_size=4", "logging.level=loud",
        "threads.opencv=-1", "source.thread_nice=20"}) {
    const auto loaded = loadAppConfig(kDefaultYaml, {bad});
    EXPECT_FALSE(loaded.ok()) << bad;
  }
}

// A profile in config/ (the keys that differ from the defaults), and the defaults.
struct Profile {
  std::string path;
  AppConfig config, defaults;
};
Profile loadProfile(const std::string& name) {
  Profile p{std::string(FLATLAND_SOURCE_DIR) + "/config/" + name, {}, {}};
  const auto config = loadAppConfig(p.path, {});
  EXPECT_TRUE(config.ok()) << config.status();
  const auto defaults = loadAppConfig(kDefaultYaml, {});
  EXPECT_TRUE(defaults.ok());
  if (config.ok()) p.config = *config;
  if (defaults.ok()) p.defaults = *defaults;
  return p;
}

TEST(AppConfigTest, TerrainProfileOverridesOnlyTheMapAndItsQuantisation) {
  const Profile terrain = loadProfile("terrain.yaml");
  EXPECT_GT(terrain.config.mapping.cell_size_m, 10 * terrain.defaults.mapping.cell_size_m);
  AppConfig rest = terrain.config;
  rest.mapping = terrain.defaults.mapping;
  rest.streaming.position_quantisation_m = terrain.defaults.streaming.position_quantisation_m;
  EXPECT_EQ(config::toYaml(rest), config::toYaml(terrain.defaults));
  // Coarser cells need coarser point cells (at most 6 per axis).
  EXPECT_FALSE(loadAppConfig(terrain.path, {"mapping.hybrid.point_cell_size_m=1"}).ok());
}

// The street profile (`./flatland bench`'s Karlsruhe replays) loads, and sets only the map's
// and the stereo matcher's keys (resolution, depth range): its 25 cm cells with the default
// 2 cm surfels do not.
TEST(AppConfigTest, StreetProfileOverridesOnlyTheMapAndTheMatcher) {
  const Profile street = loadProfile("street.yaml");
  EXPECT_EQ(street.config.mapping.cell_size_m, 0.25);
  EXPECT_EQ(street.config.stereo.downsample, 2);
  EXPECT_EQ(street.config.stereo.max_depth_m, 40);
  AppConfig rest = street.config;
  rest.mapping = street.defaults.mapping;
  rest.stereo.downsample = street.defaults.stereo.downsample;
  rest.stereo.max_depth_m = street.defaults.stereo.max_depth_m;
  EXPECT_EQ(config::toYaml(rest), config::toYaml(street.defaults));
  const auto fine_surfels = loadAppConfig(street.path, {"mapping.hybrid.point_cell_size_m=0.02"});
  ASSERT_FALSE(fine_surfels.ok());
  EXPECT_NE(fine_surfels.status().message().find("point_cell_size_m"), std::string::npos);
}

}  // namespace
}  // namespace flatland::app
