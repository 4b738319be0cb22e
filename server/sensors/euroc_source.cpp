// EuRoC MAV (ASL layout) adapter: mav0/cam0, mav0/cam1 with sensor.yaml intrinsics,
// distortion and T_BS; images rectified with OpenCV; IMU from mav0/imu0/data.csv.
#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sensors/internal/adapters.h"
#include "sensors/internal/dataset_io.h"
#include "sensors/internal/indexed_source.h"
#include "sensors/stereo_rectifier.h"

namespace flatland::sensors::internal {
namespace fs = std::filesystem;
namespace {

constexpr double kMaxGroundTruthGap_s = 0.01;

struct EurocCamera {
  PinholeCamera raw;  // with distortion
  Pose T_B_S;         // sensor to body
  double rate_hz = 20;
};

// Reads an ASL sensor.yaml. OpenCV-style "%YAML:1.0" headers are dropped first: yaml-cpp
// only accepts "%YAML 1.x".
StatusOr<YAML::Node> readSensorYaml(const std::string& path) {
  std::ifstream in(path);
  if (!in) return notFound("euroc: missing " + path);
  std::stringstream text;
  std::string line;
  while (std::getline(in, line)) text << (line.rfind("%YAML", 0) == 0 ? "" : line) << "\n";
  try {
    return YAML::Load(text.str());
  } catch (const YAML::Exception& e) {
    return invalidArgument(path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

StatusOr<Pose> readTBS(const YAML::Node& yaml, const std::string& path) {
  try {
    const auto data = yaml["T_BS"]["data"].as<std::vector<double>>();
    if (data.size() != 16) return invalidArgument(path + ": T_BS.data needs 16 numbers");
    Eigen::Matrix4d T;
    for (int i = 0; i < 16; ++i) T(i / 4, i % 4) = data[i];
    return Pose::fromMatrix(T);
  } catch (const YAML::Exception& e) {
    return invalidArgument(path + ": T_BS: " + e.msg);
  }
}

StatusOr<EurocCamera> readCamera(const std::string& path) {
  ASSIGN_OR_RETURN(YAML::Node yaml, readSensorYaml(path));
  EurocCamera cam;
  try {
    const auto k = yaml["intrinsics"].as<std::vector<double>>();
    const auto res = yaml["resolution"].as<std::vector<int>>();
    if (k.size() != 4 || res.size() != 2) {
      return invalidArgument(path + ": intrinsics needs [fu, fv, cu, cv], resolution [w, h]");
    }
    cam.raw = {res[0],
               res[1],
               k[0],
               k[1],
               k[2],
               k[3],
               yaml["distortion_coefficients"].as<std::vector<double>>()};
    if (yaml["rate_hz"]) cam.rate_hz = yaml["rate_hz"].as<double>();
  } catch (const YAML::Exception& e) {
    return invalidArgument(path + ": " + e.msg);
  }
  if (cam.raw.distortion.size() != 4 && cam.raw.distortion.size() != 5) {
    return invalidArgument(path + ": distortion_coefficients needs 4 or 5 (radial-tangential)");
  }
  RETURN_IF_ERROR(cam.raw.validate().withContext(path));
  ASSIGN_OR_RETURN(cam.T_B_S, readTBS(yaml, path));
  return cam;
}

// "timestamp_ns,filename" rows of a camera's data.csv.
StatusOr<std::vector<std::pair<int64_t, std::string>>> readImageList(const std::string& path) {
  ASSIGN_OR_RETURN(auto lines, readLines(path));
  std::vector<std::pair<int64_t, std::string>> out;
  for (const auto& line : lines) {
    const auto fields = splitFields(line.text);
    if (fields.size() != 2) {
      return invalidArgument(path + ":" + std::to_string(line.number) +
                             ": expected 'timestamp,filename'");
    }
    int64_t stamp_ns = 0;
    const char* end = fields[0].data() + fields[0].size();
    if (const auto [at, ec] = std::from_chars(fields[0].data(), end, stamp_ns);
        ec != std::errc() || at != end || stamp_ns < 0) {
      return invalidArgument(path + ":" + std::to_string(line.number) + ": timestamp '" +
                             fields[0] + "' is not a whole number of nanoseconds");
    }
    out.emplace_back(stamp_ns, fields[1]);
  }
  return out;
}

StatusOr<std::vector<ImuSample>> readImu(const std::string& path) {
  ASSIGN_OR_RETURN(auto lines, readLines(path));
  std::vector<ImuSample> out;
  out.reserve(lines.size());
  for (const auto& line : lines) {
    ASSIGN_OR_RETURN(auto v, parseNumbers(splitFields(line.text), 0, path, line.number));
    if (v.size() != 7) {
      return invalidArgument(path + ":" + std::to_string(line.number) +
                             ": expected 'timestamp,wx,wy,wz,ax,ay,az'");
    }
    ImuSample s;
    s.timestamp_s = v[0] * 1e-9;
    s.gyro_rad_s = {v[1], v[2], v[3]};
    s.accel_m_s2 = {v[4], v[5], v[6]};
    if (!out.empty() && !(s.timestamp_s > out.back().timestamp_s)) {
      return invalidArgument(path + ":" + std::to_string(line.number) +
                             ": timestamps out of order");
    }
    out.push_back(s);
  }
  return out;
}

// The pair's calibration: p_C1 = R_C1_C0 p_C0 + t_C1_C0.
StereoCalibration stereoCalibrationOf(const EurocCamera& cam0, const EurocCamera& cam1) {
  const Pose T_C1_C0 = cam1.T_B_S.inverse() * cam0.T_B_S;
  StereoCalibration calibration;
  calibration.left = cam0.raw;
  calibration.right = cam1.raw;
  calibration.R_R_L = T_C1_C0.rotationMatrix();
  calibration.t_R_L_m = T_C1_C0.translation();
  return calibration;
}

std::string mavFolder(const std::string& dir) {
  return fs::exists(joinPath(dir, "mav0")) ? joinPath(dir, "mav0") : dir;
}

}  // namespace

StatusOr<StereoCalibration> readEurocStereoCalibration(const std::string& dir) {
  const std::string mav = mavFolder(dir);
  ASSIGN_OR_RETURN(EurocCamera cam0, readCamera(joinPath(mav, "cam0/sensor.yaml")));
  ASSIGN_OR_RETURN(EurocCamera cam1, readCamera(joinPath(mav, "cam1/sensor.yaml")));
  return stereoCalibrationOf(cam0, cam1);
}

StatusOr<SourcePtr> openEuroc(const std::string& dir, int64_t max_frames) {
  const std::string mav = mavFolder(dir);
  ASSIGN_OR_RETURN(EurocCamera cam0, readCamera(joinPath(mav, "cam0/sensor.yaml")));
  ASSIGN_OR_RETURN(EurocCamera cam1, readCamera(joinPath(mav, "cam1/sensor.yaml")));
  ASSIGN_OR_RETURN(auto left_list, readImageList(joinPath(mav, "cam0/data.csv")));
  ASSIGN_OR_RETURN(auto right_list, readImageList(joinPath(mav, "cam1/data.csv")));

  const StereoCalibration calibration = stereoCalibrationOf(cam0, cam1);
  auto rectifier = std::make_shared<const StereoRectifier>(calibration);

  SourceInfo info;
  info.kind = "euroc";
  info.path = dir;
  info.has_right = true;
  info.nominal_rate_hz = cam0.rate_hz;
  info.camera = rectifier->camera();
  info.baseline_m = rectifier->baselineM();
  const Pose T_B_R = cam0.T_B_S * rectifier->T_L_R();
  info.T_B_C = T_B_R;

  std::vector<ImuSample> imu;
  const std::string imu_path = joinPath(mav, "imu0/data.csv");
  if (fs::exists(imu_path)) {
    ASSIGN_OR_RETURN(imu, readImu(imu_path));
    ASSIGN_OR_RETURN(YAML::Node imu_yaml, readSensorYaml(joinPath(mav, "imu0/sensor.yaml")));
    ASSIGN_OR_RETURN(Pose T_B_I, readTBS(imu_yaml, joinPath(mav, "imu0/sensor.yaml")));
    info.T_C_I = T_B_R.inverse() * T_B_I;
    info.has_imu = !imu.empty();
  }

  // Ground truth of the body: a TUM-format file in gt/, if any.
  std::vector<std::pair<double, Pose>> truth;
  if (fs::exists(joinPath(dir, "gt"))) {
    for (const auto& e : fs::directory_iterator(joinPath(dir, "gt"))) {
      if (e.path().extension() != ".txt") continue;
      ASSIGN_OR_RETURN(auto lines, readLines(e.path().string()));
      for (const auto& line : lines) {
        ASSIGN_OR_RETURN(auto v,
                         parseNumbers(splitFields(line.text), 0, e.path().string(), line.number));
        if (v.size() != 8) {
          return invalidArgument(e.path().string() + ":" + std::to_string(line.number) +
                                 ": expected 'timestamp tx ty tz qx qy qz qw'");
        }
        truth.emplace_back(v[0], poseFromTum({v.begin() + 1, v.end()}));
      }
      break;
    }
  }
  info.has_ground_truth = !truth.empty();

  std::map<int64_t, std::string> right_by_time(right_list.begin(), right_list.end());
  std::vector<FrameFiles> frames;
  size_t imu_next = 0;
  for (const auto& [stamp_ns, name] : left_list) {
    const auto right = right_by_time.find(stamp_ns);
    if (right == right_by_time.end()) continue;  // cam1 has no image at this instant
    FrameFiles f;
    f.timestamp_s = stamp_ns * 1e-9;
    f.gray = joinPath(mav, "cam0/data/" + name);
    f.right = joinPath(mav, "cam1/data/" + right->second);
    // IMU samples in (previous frame, this frame]; the first frame gets none.
    while (imu_next < imu.size() && imu[imu_next].timestamp_s <= f.timestamp_s) {
      if (!frames.empty() && imu[imu_next].timestamp_s > frames.back().timestamp_s) {
        f.imu.push_back(imu[imu_next]);
      }
      ++imu_next;
    }
    double best_gap = kMaxGroundTruthGap_s;
    for (const auto& [t, T_W_B] : truth) {
      if (std::abs(t - f.timestamp_s) <= best_gap) {
        best_gap = std::abs(t - f.timestamp_s);
        f.T_W_C_true = T_W_B * T_B_R;
      }
    }
    frames.push_back(std::move(f));
    if (max_frames > 0 && static_cast<int64_t>(frames.size()) >= max_frames) break;
  }
  if (frames.empty()) return invalidArgument(mav + ": no synchronised cam0/cam1 images");
  RETURN_IF_ERROR(checkIncreasing(frames, joinPath(mav, "cam0/data.csv")));
  auto rectify = [rectifier](Frame& frame) -> Status {
    rectifier->apply(frame.gray, frame.right_gray);
    return okStatus();
  };
  return SourcePtr(
      std::make_unique<IndexedSource>(std::move(info), std::move(frames), 1.0, rectify));
}

}  // namespace flatland::sensors::internal
