#include "app/persistence_stage.h"

#include "app/pipeline_metrics.h"
#include "app/state_identity.h"
#include "core/log.h"

namespace flatland::app {

StatusOr<std::unique_ptr<PersistenceStage>> PersistenceStage::open(const AppConfig& config,
                                                                   mapping::PolygonMap& map,
                                                                   metrics::Registry& registry) {
  const auto& persistence = config.persistence;
  RETURN_IF_ERROR(checkStateIdentity(persistence.state_dir, config));
  auto& journal_errors = registry.counter(
      "journal_errors", "Map journal writes that failed (the map is not crash-safe then)");
  ASSIGN_OR_RETURN(std::unique_ptr<mapping::MapJournal> journal,
                   mapping::MapJournal::open(persistence.state_dir,
                                             {persistence.snapshot_every_keyframes,
                                              persistence.snapshot_every_journal_mb << 20},
                                             map, &journal_errors));
  log::info("state folder {}: map version {} restored ({} journal records{})",
            persistence.state_dir, map.version(), journal->recordsRestored(),
            journal->tornBytes() > 0
                ? ", a torn last record of " + std::to_string(journal->tornBytes()) + " bytes cut"
                : std::string());
  return std::unique_ptr<PersistenceStage>(
      new PersistenceStage(persistence.state_dir, std::move(journal), registry));
}

PersistenceStage::PersistenceStage(std::string state_dir,
                                   std::unique_ptr<mapping::MapJournal> journal,
                                   metrics::Registry& registry)
    : state_dir_(std::move(state_dir)),
      journal_(std::move(journal)),
      timer_(stageHistogram(registry, "persistence")) {}

void PersistenceStage::record(const mapping::PolygonMap& map,
                              std::vector<mapping::CellSnapshot> changed,
                              const mapping::MapJournal::Position& keyframe, FrameTrace* trace,
                              int64_t frame) {
  StageTimer t(timer_, trace, frame, &FrameRecord::persistence_ms);
  journal_->append(map.version(), map.nextPolygonId(), std::move(changed), keyframe);
}

nlohmann::json PersistenceStage::statusJson() const {
  return {{"state_dir", state_dir_},
          {"persisted_version", journal_->persistedVersion()},
          {"resumed_at_frame", resumed_at_frame_.load()}};
}

}  // namespace flatland::app
