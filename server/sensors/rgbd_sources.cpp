// RGB-D dataset adapters: 7-Scenes and TUM RGB-D.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <regex>

#include "sensors/internal/adapters.h"
#include "sensors/internal/dataset_io.h"
#include "sensors/internal/indexed_source.h"

namespace flatland::sensors::internal {
namespace fs = std::filesystem;
namespace {

constexpr double kSevenScenesRate_hz = 30;  // Kinect v1; the dataset has no timestamps
constexpr double kTumDepthUnitsPerMetre = 5000;
constexpr double kTumMaxAssociationGap_s = 0.02;

// K from a file of 9 numbers (3x3, row-major); width and height are set by the caller.
StatusOr<PinholeCamera> readIntrinsics(const std::string& path, int width, int height) {
  ASSIGN_OR_RETURN(auto lines, readLines(path));
  std::vector<double> k;
  for (const auto& line : lines) {
    ASSIGN_OR_RETURN(auto numbers, parseNumbers(splitFields(line.text), 0, path, line.number));
    k.insert(k.end(), numbers.begin(), numbers.end());
  }
  if (k.size() != 9) {
    return invalidArgument(path + ": expected a 3x3 intrinsic matrix, got " +
                           std::to_string(k.size()) + " numbers");
  }
  PinholeCamera camera{width, height, k[0], k[4], k[2], k[5], {}};
  if (Status s = camera.validate(); !s.ok()) return s.withContext(path);
  return camera;
}

StatusOr<Eigen::Vector3d> readVector3(const std::string& path) {
  ASSIGN_OR_RETURN(auto lines, readLines(path));
  std::vector<double> v;
  for (const auto& line : lines) {
    ASSIGN_OR_RETURN(auto numbers, parseNumbers(splitFields(line.text), 0, path, line.number));
    v.insert(v.end(), numbers.begin(), numbers.end());
  }
  if (v.size() != 3) return invalidArgument(path + ": expected 3 numbers");
  const Eigen::Vector3d g(v[0], v[1], v[2]);
  if (!(g.norm() > 0)) return invalidArgument(path + ": zero vector");
  return g.normalized();
}

// A TUM list file: "timestamp rest..." lines, sorted by time.
struct Stamped {
  double t;
  std::vector<std::string> fields;  // after the timestamp
  int line;
};
StatusOr<std::vector<Stamped>> readStampedList(const std::string& path) {
  ASSIGN_OR_RETURN(auto lines, readLines(path));
  std::vector<Stamped> out;
  for (const auto& line : lines) {
    auto fields = splitFields(line.text);
    if (fields.empty())
      return invalidArgument(path + ":" + std::to_string(line.number) + ": no timestamp");
    ASSIGN_OR_RETURN(double t, parseNumber(fields[0], path, line.number));
    if (!out.empty() && !(t > out.back().t)) {
      return invalidArgument(path + ":" + std::to_string(line.number) +
                             ": timestamps out of order");
    }
    fields.erase(fields.begin());
    out.push_back({t, std::move(fields), line.number});
  }
  return out;
}

// Index of the entry nearest to t, if within max_gap.
std::optional<size_t> nearest(const std::vector<Stamped>& list, double t, double max_gap) {
  auto it = std::lower_bound(list.begin(), list.end(), t,
                             [](const Stamped& s, double value) { return s.t < value; });
  std::optional<size_t> best;
  double best_gap = max_gap;
  for (auto c : {it, it == list.begin() ? it : std::prev(it)}) {
    if (c == list.end()) continue;
    const double gap = std::abs(c->t - t);
    if (gap <= best_gap) best_gap = gap, best = static_cast<size_t>(c - list.begin());
  }
  return best;
}

}  // namespace

StatusOr<SourcePtr> openSevenScenes(const std::string& dir, int64_t max_frames) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return notFound("7scenes: no such folder " + dir);
  const std::regex pattern(R"(frame-(\d+)\.color\.(png|jpg))");
  std::map<long, std::string> colors;
  for (const auto& entry : fs::directory_iterator(dir)) {
    std::smatch m;
    const std::string name = entry.path().filename().string();
    if (std::regex_match(name, m, pattern)) colors[std::stol(m[1])] = name;
  }
  if (colors.empty()) return notFound("7scenes: no frame-N.color.png/jpg in " + dir);

  SourceInfo info;
  info.kind = "7scenes";
  info.path = dir;
  info.has_color = info.has_depth = info.has_ground_truth = true;
  info.nominal_rate_hz = kSevenScenesRate_hz;
  const std::string intrinsics = joinPath(dir, "camera-intrinsics.txt");
  if (fs::exists(intrinsics)) {
    ASSIGN_OR_RETURN(info.camera, readIntrinsics(intrinsics, 640, 480));
  } else {
    info.camera = {640, 480, 585, 585, 320, 240, {}};  // the dataset's published intrinsics
  }
  const std::string gravity = joinPath(dir, "gravity-direction.txt");
  if (fs::exists(gravity)) {
    ASSIGN_OR_RETURN(Eigen::Vector3d g, readVector3(gravity));
    info.gravity_W = g;
  }

  std::vector<FrameFiles> frames;
  for (const auto& [number, color_name] : colors) {
    const std::string stem = color_name.substr(0, color_name.find(".color"));
    FrameFiles f;
    f.timestamp_s = static_cast<double>(number) / kSevenScenesRate_hz;
    f.color = joinPath(dir, color_name);
    f.depth = joinPath(dir, stem + ".depth.png");
    if (!fs::exists(f.depth)) return notFound("7scenes: missing depth image " + f.depth);
    const std::string pose = joinPath(dir, stem + ".pose.txt");
    ASSIGN_OR_RETURN(Eigen::Matrix4d T, readMatrixFile(pose, 4));
    f.T_W_C_true = Pose::fromMatrix(T);
    frames.push_back(std::move(f));
    if (max_frames > 0 && static_cast<int64_t>(frames.size()) >= max_frames) break;
  }
  return SourcePtr(std::make_unique<IndexedSource>(std::move(info), std::move(frames), 1000.0));
}

StatusOr<SourcePtr> openTum(const std::string& dir, int64_t max_frames) {
  const std::string rgb_path = joinPath(dir, "rgb.txt");
  const std::string depth_path = joinPath(dir, "depth.txt");
  ASSIGN_OR_RETURN(auto rgb, readStampedList(rgb_path));
  ASSIGN_OR_RETURN(auto depth, readStampedList(depth_path));
  std::vector<Stamped> truth;
  const std::string truth_path = joinPath(dir, "groundtruth.txt");
  if (fs::exists(truth_path)) {
    ASSIGN_OR_RETURN(truth, readStampedList(truth_path));
    for (const auto& t : truth) {
      if (t.fields.size() != 7) {
        return invalidArgument(truth_path + ":" + std::to_string(t.line) +
                               ": expected 'timestamp tx ty tz qx qy qz qw'");
      }
    }
  }
  if (rgb.empty()) return invalidArgument(rgb_path + ": no frames");

  SourceInfo info;
  info.kind = "tum";
  info.path = dir;
  info.has_color = info.has_depth = true;
  info.has_ground_truth = !truth.empty();
  // The TUM benchmark's recommended intrinsics for the ROS default calibration, unless the
  // folder carries its own 3x3 matrix.
  info.camera = {640, 480, 525.0, 525.0, 319.5, 239.5, {}};
  for (const char* name : {"intrinsics.txt", "kinect_params.txt", "camera.txt"}) {
    if (fs::exists(joinPath(dir, name))) {
      ASSIGN_OR_RETURN(info.camera, readIntrinsics(joinPath(dir, name), 640, 480));
      break;
    }
  }

  std::vector<FrameFiles> frames;
  for (const auto& r : rgb) {
    if (r.fields.empty())
      return invalidArgument(rgb_path + ":" + std::to_string(r.line) + ": no file name");
    const auto d = nearest(depth, r.t, kTumMaxAssociationGap_s);
    if (!d) continue;  // the TUM tools drop frames without a depth partner
    if (depth[*d].fields.empty())
      return invalidArgument(depth_path + ":" + std::to_string(depth[*d].line) + ": no file name");
    FrameFiles f;
    f.timestamp_s = r.t;
    f.color = joinPath(dir, r.fields[0]);
    f.depth = joinPath(dir, depth[*d].fields[0]);
    if (const auto g = nearest(truth, r.t, kTumMaxAssociationGap_s)) {
      ASSIGN_OR_RETURN(auto v, parseNumbers(truth[*g].fields, 0, truth_path, truth[*g].line));
      f.T_W_C_true = poseFromTum(v);
    }
    frames.push_back(std::move(f));
  }
  if (frames.empty())
    return invalidArgument(dir + ": no rgb frame has a depth frame within 0.02 s");
  truncateFrames(frames, max_frames);
  info.nominal_rate_hz =
      frames.size() > 1
          ? (frames.size() - 1) / (frames.back().timestamp_s - frames.front().timestamp_s)
          : 30;
  return SourcePtr(
      std::make_unique<IndexedSource>(std::move(info), std::move(frames), kTumDepthUnitsPerMetre));
}

}  // namespace flatland::sensors::internal
