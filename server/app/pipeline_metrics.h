// The pipeline stages' shared timing metric: stage_duration_ms{stage="..."}.
#pragma once

#include <string>

#include "core/metrics.h"

namespace flatland::app {

inline metrics::Histogram& stageHistogram(metrics::Registry& registry, const std::string& stage) {
  return registry.histogram(metrics::kStageMetric, "Wall time per frame of each pipeline stage",
                            metrics::Label{"stage", stage});
}

}  // namespace flatland::app
