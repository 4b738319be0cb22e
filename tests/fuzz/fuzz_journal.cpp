// libFuzzer target: restoring a state folder whose journal is any bytes (a crash may leave
// anything at its end). It must restore or fail with a Status; a restored map must save and
// load again with the same cells, and take a new record.
#include "fuzz_support.h"
#include "mapping/map_file.h"
#include "mapping/map_journal.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace flatland::mapping;
  const MappingConfig config;
  const std::string dir = (flatland::fuzz::scratchDir() / "state").string();
  std::filesystem::remove_all(dir);
  flatland::fuzz::writeInput("state/journal.fljournal", data, size);
  PolygonMap map(config);
  auto journal = MapJournal::open(dir, {}, map);
  if (!journal.ok()) return 0;
  const std::string path = (flatland::fuzz::scratchDir() / "restored.flmap").string();
  if (!saveMap(map, path).ok()) __builtin_trap();
  auto again = loadMap(path, config);
  if (!again.ok() || again->cells().size() != map.cells().size()) __builtin_trap();
  (*journal)->append(map.version() + 1, map.nextPolygonId(), changedCells(map, 0),
                     (*journal)->position().value_or(MapJournal::Position{}));
  return 0;
}
