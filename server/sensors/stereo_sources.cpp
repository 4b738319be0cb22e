// Rectified stereo dataset adapters: Karlsruhe / KITTI-style folders and Middlebury pairs.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>

#include "sensors/internal/adapters.h"
#include "sensors/internal/dataset_io.h"
#include "sensors/internal/indexed_source.h"

namespace flatland::sensors::internal {
namespace fs = std::filesystem;
namespace {

constexpr double kKarlsruheRate_hz = 10;

// "KEY: n1 n2 ..." lines (KITTI calib.txt); non-numeric lines (calib_time) are skipped.
StatusOr<std::map<std::string, std::vector<double>>> readKeyedNumbers(const std::string& path) {
  ASSIGN_OR_RETURN(auto lines, readLines(path));
  std::map<std::string, std::vector<double>> out;
  for (const auto& line : lines) {
    const size_t colon = line.text.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = line.text.substr(0, colon);
    if (key == "calib_time") continue;
    ASSIGN_OR_RETURN(out[key],
                     parseNumbers(splitFields(line.text.substr(colon + 1)), 0, path, line.number));
  }
  return out;
}

Eigen::Matrix3d rollPitchYaw(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

std::string findFirst(const std::string& dir, const std::vector<std::string>& names) {
  for (const auto& name : names) {
    if (fs::exists(joinPath(dir, name))) return joinPath(dir, name);
  }
  return {};
}

// The file in `dir` whose name ends with one of `suffixes` (first in sorted order).
std::string findBySuffix(const std::string& dir, const std::vector<std::string>& suffixes) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  for (const auto& suffix : suffixes) {
    for (const auto& n : names) {
      if (n.size() >= suffix.size() &&
          n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0) {
        return joinPath(dir, n);
      }
    }
  }
  return {};
}

// The lowest N of the folder's I1_NNNNNN.png files.
std::optional<int> firstKarlsruheIndex(const std::string& dir) {
  std::optional<int> first;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.size() != 13 || name.rfind("I1_", 0) != 0 || name.substr(9) != ".png") continue;
    const std::string digits = name.substr(3, 6);
    if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
      continue;
    const int index = std::stoi(digits);
    if (!first || index < *first) first = index;
  }
  return first;
}

}  // namespace

StatusOr<SourcePtr> openKarlsruhe(const std::string& dir, int64_t max_frames) {
  const std::string calib_path = joinPath(dir, "calib.txt");
  ASSIGN_OR_RETURN(auto calib, readKeyedNumbers(calib_path));
  for (const char* key : {"P1", "P2"}) {
    if (calib[key].size() != 12) {
      return invalidArgument(calib_path + ": " + key + " needs 12 numbers (3x4 projection)");
    }
  }
  const auto& P1 = calib["P1"];
  const auto& P2 = calib["P2"];
  if (!(P1[0] > 0) || !(-P2[3] / P2[0] > 0)) {
    return invalidArgument(calib_path +
                           ": P1/P2 do not describe a rectified pair with positive "
                           "focal length and baseline");
  }

  // A cut of a recording starts at its first frame number, not necessarily 000000.
  const std::optional<int> first_index = firstKarlsruheIndex(dir);
  if (!first_index) return notFound("kitti: no left image I1_NNNNNN.png in " + dir);
  std::vector<FrameFiles> frames;
  for (int i = *first_index;; ++i) {
    char left[32], right[32];
    std::snprintf(left, sizeof left, "I1_%06d.png", i);
    std::snprintf(right, sizeof right, "I2_%06d.png", i);
    if (!fs::exists(joinPath(dir, left))) break;
    FrameFiles f;
    f.gray = joinPath(dir, left);
    f.right = joinPath(dir, right);
    if (!fs::exists(f.right)) return notFound("kitti: missing right image " + f.right);
    f.timestamp_s = i / kKarlsruheRate_hz;
    frames.push_back(std::move(f));
  }

  SourceInfo info;
  info.kind = "kitti";
  info.path = dir;
  info.has_right = true;
  info.nominal_rate_hz = kKarlsruheRate_hz;
  ASSIGN_OR_RETURN(GrayImage first, readGray(frames[0].gray));
  info.camera = {first.width(), first.height(), P1[0], P1[5], P1[2], P1[6], {}};
  RETURN_IF_ERROR(info.camera.validate().withContext(calib_path));
  info.baseline_m = -P2[3] / P2[0];

  const std::string ins_path = joinPath(dir, "insdata.txt");
  if (fs::exists(ins_path)) {
    ASSIGN_OR_RETURN(auto lines, readLines(ins_path));
    // One line per frame number of the whole recording; a cut's own file may instead hold
    // exactly one line per frame present.
    const size_t first_line = lines.size() == frames.size() ? 0 : size_t(*first_index);
    if (lines.size() < first_line + frames.size()) {
      return invalidArgument(ins_path + ": " + std::to_string(lines.size()) + " lines for frames " +
                             std::to_string(*first_index) + " to " +
                             std::to_string(*first_index + frames.size() - 1));
    }
    for (size_t i = 0; i < frames.size(); ++i) {
      const auto& line = lines[first_line + i];
      ASSIGN_OR_RETURN(auto v, parseNumbers(splitFields(line.text), 0, ins_path, line.number));
      if (v.size() != 10) {
        return invalidArgument(ins_path + ":" + std::to_string(line.number) +
                               ": expected 'timestamp_ns lat lon alt x y z roll pitch yaw'");
      }
      frames[i].timestamp_s = v[0] * 1e-9;
      frames[i].T_W_C_true =
          Pose(rollPitchYaw(v[7], v[8], v[9]), Eigen::Vector3d(v[4], v[5], v[6]));
    }
    info.has_ground_truth = true;
    info.ground_truth_note =
        "GPS/INS pose of the vehicle, not the camera: use the translation only";
    RETURN_IF_ERROR(checkIncreasing(frames, ins_path));
  }
  truncateFrames(frames, max_frames);
  return SourcePtr(std::make_unique<IndexedSource>(std::move(info), std::move(frames), 1.0));
}

StatusOr<SourcePtr> openMiddlebury(const std::string& dir, int64_t max_frames) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return notFound("middlebury: no such folder " + dir);
  FrameFiles f;
  f.color = findFirst(dir, {"im0.png"});
  if (f.color.empty()) f.color = findBySuffix(dir, {"_left.png", "L.png", "L.jpg"});
  f.right = findFirst(dir, {"im1.png"});
  if (f.right.empty()) f.right = findBySuffix(dir, {"_right.png", "R.png", "R.jpg"});
  if (f.color.empty() || f.right.empty()) {
    return notFound("middlebury: no image pair (im0/im1.png, *_left/_right.png, *L/*R.jpg) in " +
                    dir);
  }
  std::string truth = findFirst(dir, {"disp0GT.pfm", "disp0.pfm", "disp0GT_from_npz.pfm"});
  if (truth.empty()) truth = findBySuffix(dir, {"GT.pfm", "GT.png"});

  SourceInfo info;
  info.kind = "middlebury";
  info.path = dir;
  info.has_color = info.has_right = true;
  info.has_disparity_truth = !truth.empty();
  info.nominal_rate_hz = 1;
  ASSIGN_OR_RETURN(ColorImage first, readColor(f.color));
  const int width = first.width(), height = first.height();

  const std::string calib_path = joinPath(dir, "calib.txt");
  if (fs::exists(calib_path)) {
    // Middlebury 2014 "key=value" lines: cam0=[f 0 cx; 0 f cy; 0 0 1], doffs, baseline (mm);
    // also accepted: f=, cx0=, cy=, baseline_mm=.
    ASSIGN_OR_RETURN(auto lines, readLines(calib_path));
    std::map<std::string, std::vector<double>> kv;
    for (const auto& line : lines) {
      const size_t eq = line.text.find('=');
      if (eq == std::string::npos) continue;
      std::string value = line.text.substr(eq + 1);
      for (char& c : value) {
        if (c == '[' || c == ']' || c == ';') c = ' ';
      }
      ASSIGN_OR_RETURN(kv[line.text.substr(0, eq)],
                       parseNumbers(splitFields(value), 0, calib_path, line.number));
    }
    double fx = 0, cx = 0, cy = 0;
    if (kv["cam0"].size() == 9) {
      fx = kv["cam0"][0], cx = kv["cam0"][2], cy = kv["cam0"][5];
    } else if (kv["f"].size() == 1 && kv["cx0"].size() == 1 && kv["cy"].size() == 1) {
      fx = kv["f"][0], cx = kv["cx0"][0], cy = kv["cy"][0];
    } else {
      return invalidArgument(calib_path + ": needs cam0=[...] or f=, cx0=, cy=");
    }
    const auto& baseline = kv.count("baseline") ? kv["baseline"] : kv["baseline_mm"];
    if (baseline.size() != 1 || !(baseline[0] > 0)) {
      return invalidArgument(calib_path + ": needs a positive baseline (mm)");
    }
    info.camera = {width, height, fx, fx, cx, cy, {}};
    RETURN_IF_ERROR(info.camera.validate().withContext(calib_path));
    info.baseline_m = baseline[0] / 1000.0;
    info.disparity_offset_px = kv["doffs"].empty() ? 0.0 : kv["doffs"][0];
  } else {
    // Without calibration only disparities are meaningful; the intrinsics are nominal.
    info.camera = {
        width,        height, static_cast<double>(width), static_cast<double>(width), width / 2.0,
        height / 2.0, {}};
    info.ground_truth_note = "no calib.txt: nominal intrinsics, no metric depth";
  }

  auto attach_truth = [truth](Frame& frame) -> Status {
    if (truth.empty()) return okStatus();
    if (truth.size() > 4 && truth.substr(truth.size() - 4) == ".pfm") {
      ASSIGN_OR_RETURN(frame.disparity_true_px, readPfm(truth));
    } else {
      ASSIGN_OR_RETURN(GrayImage gt, readGray(truth));  // pixel value = disparity, 0 = unknown
      frame.disparity_true_px = Image<float>(gt.width(), gt.height());
      for (int y = 0; y < gt.height(); ++y) {
        for (int x = 0; x < gt.width(); ++x) {
          frame.disparity_true_px.at(x, y) =
              gt.at(x, y) == 0 ? std::numeric_limits<float>::quiet_NaN() : gt.at(x, y);
        }
      }
    }
    if (frame.disparity_true_px.width() != frame.gray.width() ||
        frame.disparity_true_px.height() != frame.gray.height()) {
      return invalidArgument(truth + ": ground-truth size differs from the images");
    }
    return okStatus();
  };
  std::vector<FrameFiles> frames{f};
  truncateFrames(frames, max_frames);
  return SourcePtr(
      std::make_unique<IndexedSource>(std::move(info), std::move(frames), 1.0, attach_truth));
}

}  // namespace flatland::sensors::internal
