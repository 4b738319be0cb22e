#include "stereo/stereo_evaluation.h"

#include <chrono>

namespace flatland::stereo {

StatusOr<StereoEvaluation> evaluateStereo(sensors::FrameSource& source,
                                          const DisparityFunction& matcher,
                                          double bad_threshold_px) {
  if (!source.info().has_right) {
    return invalidArgument("source " + source.info().kind + ":" + source.info().path +
                           " has no right images");
  }
  StereoEvaluation result;
  double total_ms = 0;
  int64_t evaluated = 0;
  double bad = 0, estimated = 0;
  sensors::Frame frame;
  while (true) {
    ASSIGN_OR_RETURN(bool got, source.next(frame));
    if (!got) break;
    const auto start = std::chrono::steady_clock::now();
    ASSIGN_OR_RETURN(DisparityImage disparity, matcher(frame.gray, frame.right_gray));
    total_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    ++result.pairs;
    if (!frame.disparity_true_px.empty()) {
      const DisparityError e =
          evaluateDisparity(disparity, frame.disparity_true_px, bad_threshold_px);
      bad += e.bad_fraction * e.evaluated_pixels;
      estimated += e.density * e.evaluated_pixels;
      evaluated += e.evaluated_pixels;
      ++result.pairs_with_truth;
    }
  }
  if (result.pairs == 0) return invalidArgument("source has no frames");
  result.mean_ms_per_pair = total_ms / result.pairs;
  if (evaluated > 0) {
    result.bad_fraction = bad / evaluated;
    result.density = estimated / evaluated;
  }
  return result;
}

}  // namespace flatland::stereo
