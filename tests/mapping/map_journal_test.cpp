// The map journal: what it persisted survives a crash (after the writer finished, a torn
// last record), through snapshots, and the replay position comes back with the map.
#include "mapping/map_journal.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "map_compare.h"
#include "mapping/map_file.h"

namespace flatland::mapping {
namespace {

namespace fs = std::filesystem;

fs::path freshDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("flatland_journal_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

MappingConfig config() {
  MappingConfig c;
  c.max_range_m = 100;
  return c;
}

// Keyframe k: a noisy floor and wall seen from 0.25 k m further along x.
Keyframe keyframe(int k, std::vector<Eigen::Vector3f>& points) {
  std::mt19937 rng(k);
  std::normal_distribution<double> g(0, 0.002);
  points.clear();
  for (double x = 0.005; x < 1.2; x += 0.01) {
    for (double y = 0.005; y < 0.6; y += 0.01) {
      points.emplace_back(x, y, -1.0 + g(rng));        // floor, 1 m under the camera
      points.emplace_back(x, 0.55 + g(rng), y - 1.0);  // wall
    }
  }
  return Keyframe{static_cast<uint64_t>(100 + k),
                  Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.25 * k, 0.3, 1.0)),
                  points,
                  {},
                  0};
}

MapJournal::Position positionOf(const Keyframe& kf, int k) { return {kf.id, 10 * k, kf.T_W_C}; }

// What the mapper does after keyframe k: integrates it and journals the cells it changed.
void integrate(MapJournal& journal, PolygonMap& map, int k, std::vector<Eigen::Vector3f>& points) {
  const uint64_t before = map.version();
  const Keyframe kf = keyframe(k, points);
  map.integrate(kf);
  journal.append(map.version(), map.nextPolygonId(), changedCells(map, before), positionOf(kf, k));
}

TEST(MapJournalTest, AcknowledgedKeyframesSurviveACrashAndSnapshots) {
  for (const int snapshot_every : {100, 3}) {
    SCOPED_TRACE("snapshot every " + std::to_string(snapshot_every));
    const fs::path dir = freshDir("crash" + std::to_string(snapshot_every));
    PolygonMap map(config());
    std::vector<Eigen::Vector3f> points;
    {
      auto journal = MapJournal::open(dir.string(), {snapshot_every}, map);
      ASSERT_TRUE(journal.ok()) << journal.status();
      EXPECT_FALSE((*journal)->position());
      for (int k = 0; k < 7; ++k) integrate(**journal, map, k, points);
      EXPECT_EQ((*journal)->snapshotsRequested(), snapshot_every == 3 ? 2 : 0);
    }  // the writer finishes; then a crash: nothing but the records is on disk
    PolygonMap restored(config());
    auto journal = MapJournal::open(dir.string(), {snapshot_every}, restored);
    ASSERT_TRUE(journal.ok()) << journal.status();
    flatland::testing::expectSameMap(map, restored);
    ASSERT_TRUE((*journal)->position());
    EXPECT_EQ((*journal)->position()->keyframe_id, 106u);
    EXPECT_EQ((*journal)->position()->frame_index, 60);
    EXPECT_TRUE((*journal)->position()->T_W_C.isApprox(keyframe(6, points).T_W_C));
    EXPECT_EQ((*journal)->tornBytes(), 0);
    // And it goes on: a keyframe after the restart, and another restart.
    integrate(**journal, restored, 7, points);
    map.integrate(keyframe(7, points));
    journal->reset();
    PolygonMap again(config());
    ASSERT_TRUE(MapJournal::open(dir.string(), {snapshot_every}, again).ok());
    SCOPED_TRACE("after a keyframe more and another restart");
    flatland::testing::expectSameMap(map, again);
    fs::remove_all(dir);
  }
}

// A journal past its byte bound is replaced by a snapshot at the next record, whatever the
// record count: the folder stays within about a snapshot and the bound.
TEST(MapJournalTest, AJournalPastItsByteBoundIsReplacedByASnapshot) {
  for (const int64_t bound : {int64_t{64} << 20, int64_t{1}}) {
    SCOPED_TRACE("bound " + std::to_string(bound) + " bytes");
    const fs::path dir = freshDir("bound" + std::to_string(bound));
    PolygonMap map(config());
    std::vector<Eigen::Vector3f> points;
    {
      auto journal = MapJournal::open(dir.string(), {100, bound}, map);
      ASSERT_TRUE(journal.ok()) << journal.status();
      for (int k = 0; k < 5; ++k) integrate(**journal, map, k, points);
    }  // the writer finishes what is pending
    const auto journal_bytes = fs::file_size(dir / "journal.fljournal");
    if (bound == 1) {
      EXPECT_LT(journal_bytes, 1024u) << "the last record became a snapshot";
      EXPECT_TRUE(fs::exists(dir / "map.flmap"));
    } else {
      EXPECT_GT(journal_bytes, 100u << 10) << "five records of whole cells";
      EXPECT_FALSE(fs::exists(dir / "map.flmap"));
    }
    PolygonMap restored(config());
    auto journal = MapJournal::open(dir.string(), {100, bound}, restored);
    ASSERT_TRUE(journal.ok()) << journal.status();
    flatland::testing::expectSameMap(map, restored);
    EXPECT_EQ((*journal)->position()->keyframe_id, 104u);
    fs::remove_all(dir);
  }
}

TEST(MapJournalTest, ATornLastRecordIsCutAndTheOneBeforeRestored) {
  const fs::path dir = freshDir("torn");
  PolygonMap map(config()), before_last(config());
  std::vector<Eigen::Vector3f> points;
  {
    auto journal = MapJournal::open(dir.string(), {}, map);
    ASSERT_TRUE(journal.ok());
    for (int k = 0; k < 3; ++k) integrate(**journal, map, k, points);
  }
  const uintmax_t size_before_last = fs::file_size(dir / "journal.fljournal");
  before_last.restore(map.cells(), map.version(), map.nextPolygonId());
  {
    PolygonMap continued(config());
    auto journal = MapJournal::open(dir.string(), {}, continued);
    ASSERT_TRUE(journal.ok());
    integrate(**journal, continued, 3, points);
  }
  const uintmax_t full = fs::file_size(dir / "journal.fljournal");
  // The crash came in the middle of the last write: its first 100 bytes reached the disk.
  fs::resize_file(dir / "journal.fljournal", size_before_last + 100);
  PolygonMap restored(config());
  auto journal = MapJournal::open(dir.string(), {}, restored);
  ASSERT_TRUE(journal.ok()) << journal.status();
  EXPECT_EQ((*journal)->tornBytes(), 100);
  EXPECT_EQ(fs::file_size(dir / "journal.fljournal"), size_before_last);
  flatland::testing::expectSameMap(before_last, restored);
  EXPECT_EQ((*journal)->position()->keyframe_id, 102u);
  EXPECT_GT(full, size_before_last + 100);
  // A flipped byte inside the last record is the same: its checksum fails.
  journal->reset();
  {
    std::fstream f(dir / "journal.fljournal", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(size_before_last) - 10);
    f.put('\x5a');
  }
  PolygonMap two(config());
  journal = MapJournal::open(dir.string(), {}, two);
  ASSERT_TRUE(journal.ok());
  EXPECT_GT((*journal)->tornBytes(), 0);
  EXPECT_EQ((*journal)->position()->keyframe_id, 101u);
  fs::remove_all(dir);
}

TEST(MapJournalTest, UnreadableStateIsANamedError) {
  const fs::path dir = freshDir("bad");
  fs::create_directories(dir);
  std::ofstream(dir / "journal.fljournal") << "not a journal at all";
  PolygonMap map(config());
  auto journal = MapJournal::open(dir.string(), {}, map);
  ASSERT_FALSE(journal.ok());
  EXPECT_NE(journal.status().message().find("journal.fljournal: not a Flatland map journal"),
            std::string::npos)
      << journal.status();
  fs::remove(dir / "journal.fljournal");
  std::ofstream(dir / "map.flmap") << "FLMAP\r\n\x1a truncated";
  journal = MapJournal::open(dir.string(), {}, map);
  ASSERT_FALSE(journal.ok());
  EXPECT_NE(journal.status().message().find("map.flmap"), std::string::npos);
  EXPECT_FALSE(MapJournal::open(dir.string(), {0}, map).ok()) << "a snapshot every 0 records";
  EXPECT_FALSE(MapJournal::open(dir.string(), {100, 0}, map).ok()) << "every 0 bytes";
  fs::remove_all(dir);
}

}  // namespace
}  // namespace flatland::mapping
