#include "odometry/trajectory_evaluation.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <regex>

#include "core/text_file.h"

namespace flatland::odometry {
namespace fs = std::filesystem;

namespace {

constexpr double kSevenScenesRate_hz = 30;

StatusOr<Trajectory> readSevenScenesFolder(const std::string& dir) {
  const std::regex pattern(R"(frame-(\d+)\.pose\.txt)");
  std::map<long, std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::smatch m;
    const std::string name = e.path().filename().string();
    if (std::regex_match(name, m, pattern)) files[std::stol(m[1])] = e.path().string();
  }
  if (files.empty()) return notFound(dir + ": no frame-N.pose.txt files");
  Trajectory out;
  for (const auto& [n, file] : files) {
    ASSIGN_OR_RETURN(Eigen::Matrix4d T, readMatrixFile(file, 4));
    out.push_back({n / kSevenScenesRate_hz, Pose::fromMatrix(T)});
  }
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  const double upper = v[v.size() / 2];
  if (v.size() % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(v.begin(), v.begin() + v.size() / 2));
}

double rms(const std::vector<double>& v) {
  double sum = 0;
  for (double x : v) sum += x * x;
  return v.empty() ? 0 : std::sqrt(sum / v.size());
}

double mean(const std::vector<double>& v) {
  double sum = 0;
  for (double x : v) sum += x;
  return v.empty() ? 0 : sum / v.size();
}

}  // namespace

StatusOr<Trajectory> readTrajectory(const std::string& path, const std::string& times_path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return readSevenScenesFolder(path);
  ASSIGN_OR_RETURN(auto lines, readLines(path));
  std::vector<double> times;
  if (!times_path.empty()) {
    ASSIGN_OR_RETURN(auto time_lines, readLines(times_path));
    for (const auto& l : time_lines) {
      ASSIGN_OR_RETURN(auto v, parseNumbers(splitFields(l.text), 0, times_path, l.number));
      if (v.size() != 1)
        return invalidArgument(times_path + ":" + std::to_string(l.number) +
                               ": expected one timestamp");
      times.push_back(v[0]);
    }
  }
  const bool euroc = fs::path(path).extension() == ".csv";
  Trajectory out;
  for (size_t i = 0; i < lines.size(); ++i) {
    const auto& line = lines[i];
    ASSIGN_OR_RETURN(auto v, parseNumbers(splitFields(line.text), 0, path, line.number));
    const std::string where = path + ":" + std::to_string(line.number);
    TimedPose p;
    if (euroc) {
      if (v.size() < 8)
        return invalidArgument(where + ": expected 'timestamp_ns, px, py, pz, qw, qx, qy, qz'");
      p.timestamp_s = v[0] * 1e-9;
      p.pose = Pose(Eigen::Quaterniond(v[4], v[5], v[6], v[7]), Eigen::Vector3d(v[1], v[2], v[3]));
    } else if (v.size() == 12) {
      Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
      for (int k = 0; k < 12; ++k) T(k / 4, k % 4) = v[k];
      if (!times.empty() && i >= times.size())
        return invalidArgument(times_path + ": fewer timestamps than poses");
      p.timestamp_s = times.empty() ? static_cast<double>(i) : times[i];
      p.pose = Pose::fromMatrix(T);
    } else if (v.size() == 8) {
      p.timestamp_s = v[0];
      p.pose = poseFromTum({v.begin() + 1, v.end()});
    } else {
      return invalidArgument(where + ": expected 8 numbers (TUM) or 12 (KITTI), got " +
                             std::to_string(v.size()));
    }
    if (!p.pose.translation().allFinite() || !p.pose.rotation().coeffs().allFinite()) {
      return invalidArgument(where + ": non-finite pose");
    }
    if (!out.empty() && p.timestamp_s < out.back().timestamp_s) {
      return invalidArgument(where + ": timestamps out of order");
    }
    out.push_back(p);
  }
  if (out.empty()) return invalidArgument(path + ": no poses");
  return out;
}

std::vector<std::pair<size_t, size_t>> associate(const Trajectory& estimate,
                                                 const Trajectory& ground_truth, double max_dt_s) {
  // Each pose of the shorter trajectory takes the nearest pose in time of the longer one
  // (the first of equals), if at most max_dt_s away: evo's association, which the published
  // reference values use.
  const bool estimate_shorter = estimate.size() <= ground_truth.size();
  const Trajectory& shorter = estimate_shorter ? estimate : ground_truth;
  const Trajectory& longer = estimate_shorter ? ground_truth : estimate;
  std::vector<std::pair<size_t, size_t>> matches;
  for (size_t i = 0; i < shorter.size(); ++i) {
    const double t = shorter[i].timestamp_s;
    const auto it =
        std::lower_bound(longer.begin(), longer.end(), t,
                         [](const TimedPose& p, double value) { return p.timestamp_s < value; });
    size_t best = longer.size();
    double best_dt = std::numeric_limits<double>::infinity();
    if (it != longer.begin()) {
      // The first pose of the run of equal timestamps just before t.
      auto before = std::prev(it);
      while (before != longer.begin() && std::prev(before)->timestamp_s == before->timestamp_s)
        --before;
      best = static_cast<size_t>(before - longer.begin());
      best_dt = t - before->timestamp_s;
    }
    if (it != longer.end() && it->timestamp_s - t < best_dt) {
      best = static_cast<size_t>(it - longer.begin());
      best_dt = it->timestamp_s - t;
    }
    if (best < longer.size() && best_dt <= max_dt_s) {
      matches.emplace_back(estimate_shorter ? i : best, estimate_shorter ? best : i);
    }
  }
  return matches;
}

StatusOr<Alignment> parseAlignment(const std::string& name) {
  if (name == "none") return Alignment::kNone;
  if (name == "se3") return Alignment::kSe3;
  if (name == "sim3") return Alignment::kSim3;
  return invalidArgument("--align must be none, se3 or sim3, got '" + name + "'");
}

StatusOr<AteResult> computeAte(const Trajectory& estimate, const Trajectory& ground_truth,
                               double max_dt_s, Alignment alignment) {
  const auto matches = associate(estimate, ground_truth, max_dt_s);
  if (matches.size() < 3) {
    return invalidArgument("only " + std::to_string(matches.size()) + " poses associate within " +
                           std::to_string(max_dt_s) + " s: check the timestamps (and --max-dt)");
  }
  Eigen::Matrix3Xd est(3, matches.size()), gt(3, matches.size());
  for (size_t k = 0; k < matches.size(); ++k) {
    est.col(k) = estimate[matches[k].first].pose.translation();
    gt.col(k) = ground_truth[matches[k].second].pose.translation();
  }
  AteResult result;
  result.pairs = matches.size();
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  if (alignment != Alignment::kNone) T = Eigen::umeyama(est, gt, alignment == Alignment::kSim3);
  result.scale = T.topLeftCorner<3, 3>().col(0).norm();
  result.T_gt_est =
      Pose(Eigen::Matrix3d(T.topLeftCorner<3, 3>() / result.scale), T.topRightCorner<3, 1>());
  std::vector<double> errors(matches.size());
  for (size_t k = 0; k < matches.size(); ++k) {
    const Eigen::Vector3d aligned = T.topLeftCorner<3, 3>() * est.col(k) + T.topRightCorner<3, 1>();
    errors[k] = (aligned - gt.col(k)).norm();
  }
  result.rmse_m = rms(errors);
  result.mean_m = mean(errors);
  result.median_m = median(errors);
  result.max_m = *std::max_element(errors.begin(), errors.end());
  return result;
}

StatusOr<RpeResult> computeRpe(const Trajectory& estimate, const Trajectory& ground_truth,
                               double max_dt_s, double delta, bool delta_in_frames) {
  if (!(delta > 0)) return invalidArgument("RPE delta must be positive");
  const auto matches = associate(estimate, ground_truth, max_dt_s);
  std::vector<double> translation, rotation_deg;
  for (size_t a = 0; a < matches.size(); ++a) {
    size_t b = a;
    if (delta_in_frames) {
      b = a + static_cast<size_t>(std::lround(delta));
    } else {
      // The first pose at least `delta` later (a nanosecond of slack for decimal timestamps).
      const double target = estimate[matches[a].first].timestamp_s + delta - 1e-9;
      while (b < matches.size() && estimate[matches[b].first].timestamp_s < target) ++b;
    }
    if (b >= matches.size()) break;
    const Pose& e0 = estimate[matches[a].first].pose;
    const Pose& e1 = estimate[matches[b].first].pose;
    const Pose& g0 = ground_truth[matches[a].second].pose;
    const Pose& g1 = ground_truth[matches[b].second].pose;
    const Pose error = (g0.inverse() * g1).inverse() * (e0.inverse() * e1);
    translation.push_back(error.translation().norm());
    rotation_deg.push_back(error.angle() * 180.0 / M_PI);
  }
  if (translation.empty()) {
    return invalidArgument("no pose pairs " + std::to_string(delta) +
                           (delta_in_frames ? " frames" : " s") + " apart associate");
  }
  RpeResult r;
  r.pairs = translation.size();
  r.translation_rmse_m = rms(translation);
  r.translation_mean_m = mean(translation);
  r.translation_median_m = median(translation);
  r.rotation_rmse_deg = rms(rotation_deg);
  r.rotation_mean_deg = mean(rotation_deg);
  return r;
}

}  // namespace flatland::odometry
