#include "odometry/loop_closure.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "odometry/keyframe_gate.h"
#include "odometry/trajectory_evaluation.h"
#include "odometry/visual_odometry.h"
#include "sensors/synthetic_source.h"
#include "test_data.h"

namespace flatland::odometry {
namespace {

std::unique_ptr<sensors::SyntheticSource> openLoop(int64_t max_frames = 0) {
  auto source = sensors::SyntheticSource::open(
      flatland::testing::sourcePath("config/worlds/loop.yaml"), {}, max_frames);
  EXPECT_TRUE(source.ok()) << source.status().message();
  return std::move(*source);
}

TEST(LoopClosureTest, ClosingTheLoopRemovesMostOfTheOdometryDrift) {
  auto source = openLoop();
  const OdometryConfig odometry;
  const LoopClosureConfig config;
  // Odometry drifts here because the focal length it believes is 3 % off, a plausible
  // calibration error (measured: 0.16 m keyframe ATE over the 32 m loop, 0.02 m with the
  // true focal length).
  sensors::PinholeCamera camera = source->info().camera;
  camera.fx *= 1.03, camera.fy *= 1.03;
  VisualOdometry vo(odometry, camera);
  KeyframeGate gate(odometry.keyframe_translation_m, odometry.keyframe_rotation_rad);
  LoopCloser closer(config, odometry, camera);
  Trajectory truth, drifted;
  std::vector<LoopClosure> closures;
  sensors::Frame frame;
  while (source->next(frame).value()) {
    if (frame.index == 0) vo.initialise(*frame.T_W_C_true);
    const VoResult r =
        vo.track(frame.gray, frame.depth, frame.timestamp_s, frame.imu, source->info().T_C_I);
    if (!gate.accept(r.T_W_C)) continue;
    truth.push_back({frame.timestamp_s, *frame.T_W_C_true});
    drifted.push_back({frame.timestamp_s, r.T_W_C});
    for (auto& c :
         closer.addKeyframe(static_cast<uint64_t>(frame.index), r.T_W_C, frame.gray, frame.depth))
      closures.push_back(std::move(c));
  }
  ASSERT_EQ(closer.size(), truth.size());
  Trajectory corrected;
  for (size_t i = 0; i < closer.size(); ++i)
    corrected.push_back({truth[i].timestamp_s, closer.pose(i)});
  const double before = computeAte(drifted, truth, 0.001, Alignment::kSe3)->rmse_m;
  const double after = computeAte(corrected, truth, 0.001, Alignment::kSe3)->rmse_m;
  const LoopClosureStats& stats = closer.stats();
  std::printf(
      "%zu keyframes: keyframe ATE %.4f m odometry, %.4f m with %d loop edges (%d candidates, %d "
      "failed verification, %d inconsistent); %.1f ms per keyframe check, %.1f ms per solve\n",
      closer.size(), before, after, stats.closures, stats.candidates,
      stats.rejected_by_verification, stats.rejected_by_consistency,
      stats.check_ms_total / stats.keyframes,
      stats.optimisations ? stats.optimise_ms_total / stats.optimisations : 0.0);
  ASSERT_GT(before, 0.1);  // the odometry does drift
  ASSERT_FALSE(closures.empty());
  EXPECT_LE(after, 0.3 * before);
  // No kept closure is an aliased place (those are metres off); the worst measured 0.21 m, a
  // view metres away through the miscalibrated camera.
  double worst_m = 0;
  for (const LoopClosure& c : closures) {
    const auto truthOf = [&](uint64_t id) {
      for (size_t i = 0; i < closer.size(); ++i)
        if (closer.keyframeId(i) == id) return truth[i].pose;
      return Pose();
    };
    const Pose T_old_new_true = truthOf(c.matched_id).inverse() * truthOf(c.keyframe_id);
    worst_m =
        std::max(worst_m, (T_old_new_true.translation() - c.check.T_old_new.translation()).norm());
  }
  EXPECT_LT(worst_m, 0.3) << "of " << closures.size() << " closures";
}

TEST(LoopClosureTest, VerificationRefusesAFalseCandidateAndMeasuresATrueOne) {
  auto source = openLoop(500);
  LoopCloser closer(LoopClosureConfig{}, OdometryConfig{}, source->info().camera);
  sensors::Frame first, frame;
  ASSERT_TRUE(source->next(first).value());
  closer.addKeyframe(0, *first.T_W_C_true, first.gray, first.depth);
  auto verifyFrame = [&](int64_t index) {
    source->seek(index);
    EXPECT_TRUE(source->next(frame).value());
    return closer.verify(0, *closer.extract(frame.gray, frame.depth), frame.depth);
  };

  const LoopCheck near = verifyFrame(10);  // 0.33 m further along the same side
  ASSERT_TRUE(near.accepted) << near.reason;
  const Pose truth = first.T_W_C_true->inverse() * *frame.T_W_C_true;
  EXPECT_LT((truth.translation() - near.T_old_new.translation()).norm(), 0.02);
  EXPECT_LT((truth.inverse() * near.T_old_new).angle(), 0.01);

  const LoopCheck far = verifyFrame(480);  // the far side of the loop, looking the other way
  EXPECT_FALSE(far.accepted) << far.inliers << " inliers, rms " << far.rms_m;
  EXPECT_FALSE(far.reason.empty());
}

}  // namespace
}  // namespace flatland::odometry
