// Evaluates a disparity matcher on every stereo pair of a FrameSource: Middlebury's bad-2.0
// rate against the source's ground-truth disparity (where it has one) and time per pair.
#pragma once

#include <functional>

#include "sensors/frame_source.h"
#include "stereo/stereo_matcher.h"

namespace flatland::stereo {

using DisparityFunction =
    std::function<StatusOr<DisparityImage>(const GrayImage& left, const GrayImage& right)>;

struct StereoEvaluation {
  int64_t pairs = 0;
  int64_t pairs_with_truth = 0;
  double bad_fraction = 0;  // over all ground-truth pixels of all pairs; missing = bad
  double density = 0;
  double mean_ms_per_pair = 0;
};

// Fails when the source has no stereo pairs or a frame cannot be read.
StatusOr<StereoEvaluation> evaluateStereo(sensors::FrameSource& source,
                                          const DisparityFunction& matcher,
                                          double bad_threshold_px = 2.0);

}  // namespace flatland::stereo
