// EuRoC MAV (ASL layout) adapter: mav0/cam0, mav0/cam1 with sensor.yaml intrinsics,
// distortion and T_BS; images rectified with OpenCV; IMU from mav0/imu0/data.csv.
#include <yaml-cpp/yaml.h>

#include <Eigen/Core>  // before opencv2/core/eigen.hpp, which needs it
#include <charconv>
#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "sensors/internal/adapters.h"
#include "sensors/internal/dataset_io.h"
#include "sensors/internal/indexed_source.h"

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

cv::Mat toCv(const Eigen::Matrix3d& m) {
  cv::Mat out;
  cv::eigen2cv(m, out);
  return out;
}

struct Rectifier {
  cv::Mat map_left_x, map_left_y, map_right_x, map_right_y;
  void apply(GrayImage& left, GrayImage& right) const {
    for (auto [image, mx, my] : {std::tuple{&left, &map_left_x, &map_left_y},
                                 std::tuple{&right, &map_right_x, &map_right_y}}) {
      GrayImage out(image->width(), image->height());
      cv::remap(cv::Mat(image->height(), image->width(), CV_8UC1, image->data()),
                cv::Mat(out.height(), out.width(), CV_8UC1, out.data()), *mx, *my,
                cv::INTER_LINEAR);
      *image = std::move(out);
    }
  }
};

}  // namespace

StatusOr<SourcePtr> openEuroc(const std::string& dir, int64_t max_frames) {
  const std::string mav = fs::exists(joinPath(dir, "mav0")) ? joinPath(dir, "mav0") : dir;
  ASSIGN_OR_RETURN(EurocCamera cam0, readCamera(joinPath(mav, "cam0/sensor.yaml")));
  ASSIGN_OR_RETURN(EurocCamera cam1, readCamera(joinPath(mav, "cam1/sensor.yaml")));
  ASSIGN_OR_RETURN(auto left_list, readImageList(joinPath(mav, "cam0/data.csv")));
  ASSIGN_OR_RETURN(auto right_list, readImageList(joinPath(mav, "cam1/data.csv")));

  // Stereo rectification: p_C1 = R p_C0 + T.
  const Pose T_C1_C0 = cam1.T_B_S.inverse() * cam0.T_B_S;
  const cv::Size size(cam0.raw.width, cam0.raw.height);
  auto K = [](const PinholeCamera& c) {
    Eigen::Matrix3d k;
    k << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1;
    return toCv(k);
  };
  cv::Mat R0, R1, P0, P1, Q;
  cv::Mat T = (cv::Mat_<double>(3, 1) << T_C1_C0.translation().x(), T_C1_C0.translation().y(),
               T_C1_C0.translation().z());
  const cv::Mat D0(cam0.raw.distortion), D1(cam1.raw.distortion);
  cv::stereoRectify(K(cam0.raw), D0, K(cam1.raw), D1, size, toCv(T_C1_C0.rotationMatrix()), T, R0,
                    R1, P0, P1, Q, cv::CALIB_ZERO_DISPARITY, 0);
  auto rectifier = std::make_shared<Rectifier>();
  cv::initUndistortRectifyMap(K(cam0.raw), D0, R0, P0, size, CV_32FC1, rectifier->map_left_x,
                              rectifier->map_left_y);
  cv::initUndistortRectifyMap(K(cam1.raw), D1, R1, P1, size, CV_32FC1, rectifier->map_right_x,
                              rectifier->map_right_y);

  SourceInfo info;
  info.kind = "euroc";
  info.path = dir;
  info.has_right = true;
  info.nominal_rate_hz = cam0.rate_hz;
  info.camera = {size.width,
                 size.height,
                 P0.at<double>(0, 0),
                 P0.at<double>(1, 1),
                 P0.at<double>(0, 2),
                 P0.at<double>(1, 2),
                 {}};
  info.baseline_m = -P1.at<double>(0, 3) / P1.at<double>(0, 0);
  // The rectified left camera R is the raw one turned by R0: p_R = R0 p_C0.
  Eigen::Matrix3d R0e;
  cv::cv2eigen(R0, R0e);
  const Pose T_C0_R(Eigen::Matrix3d(R0e.transpose()), Eigen::Vector3d::Zero());
  const Pose T_B_R = cam0.T_B_S * T_C0_R;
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
