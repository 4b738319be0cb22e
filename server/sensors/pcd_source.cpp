// pcd: a folder of PCD clouds (organized or not), in file-name order, with an optional
// poses.txt (TUM format, one line per cloud) giving each cloud's T_W_C.
#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "sensors/internal/adapters.h"
#include "sensors/internal/dataset_io.h"

namespace flatland::sensors::internal {
namespace fs = std::filesystem;
namespace {

bool hasField(const pcl::PCLPointCloud2& cloud, const std::string& name) {
  return std::any_of(cloud.fields.begin(), cloud.fields.end(),
                     [&](const pcl::PCLPointField& f) { return f.name == name; });
}

class PcdSource : public FrameSource {
 public:
  PcdSource(SourceInfo info, std::vector<std::string> files, std::vector<std::optional<Pose>> poses)
      : info_(std::move(info)), files_(std::move(files)), poses_(std::move(poses)) {
    info_.frame_count = static_cast<int64_t>(files_.size());
  }
  const SourceInfo& info() const override { return info_; }

  StatusOr<bool> next(Frame& frame) override {
    if (failed_ || next_ >= files_.size()) return false;
    const std::string& path = files_[next_];
    pcl::PCLPointCloud2 blob;
    int result = -1;
    try {
      result = pcl::io::loadPCDFile(path, blob);
    } catch (const std::exception& e) {
      failed_ = true;
      return dataLoss("cannot read PCD " + path + ": " + e.what());
    }
    if (result < 0 || !hasField(blob, "x") || !hasField(blob, "y") || !hasField(blob, "z")) {
      failed_ = true;
      return dataLoss("cannot read PCD " + path + " (corrupt, truncated or without x y z)");
    }
    frame = Frame{};
    frame.index = static_cast<int64_t>(next_);
    frame.timestamp_s = static_cast<double>(next_) / info_.nominal_rate_hz;
    frame.T_W_C_true = poses_[next_];
    PointCloud& out = frame.cloud;
    out.width = static_cast<int>(blob.width);
    out.height = static_cast<int>(blob.height);
    const bool has_rgb = hasField(blob, "rgb") || hasField(blob, "rgba");
    if (has_rgb) {
      pcl::PointCloud<pcl::PointXYZRGB> cloud;
      pcl::fromPCLPointCloud2(blob, cloud);
      out.points_C.reserve(cloud.size());
      out.colors.reserve(cloud.size());
      for (const auto& p : cloud) {
        out.points_C.emplace_back(p.x, p.y, p.z);
        out.colors.push_back({p.r, p.g, p.b});
      }
    } else {
      pcl::PointCloud<pcl::PointXYZ> cloud;
      pcl::fromPCLPointCloud2(blob, cloud);
      out.points_C.reserve(cloud.size());
      for (const auto& p : cloud) out.points_C.emplace_back(p.x, p.y, p.z);
    }
    ++next_;
    return true;
  }

 private:
  SourceInfo info_;
  std::vector<std::string> files_;
  std::vector<std::optional<Pose>> poses_;
  size_t next_ = 0;
  bool failed_ = false;
};

}  // namespace

StatusOr<SourcePtr> openPcd(const std::string& dir, int64_t max_frames) {
  pcl::console::setVerbosityLevel(pcl::console::L_ERROR);
  std::error_code ec;
  std::vector<std::string> files;
  if (fs::is_regular_file(dir, ec)) {
    files.push_back(dir);  // a single cloud
  } else if (fs::is_directory(dir, ec)) {
    for (const auto& e : fs::directory_iterator(dir)) {
      if (e.path().extension() == ".pcd") files.push_back(e.path().string());
    }
    std::sort(files.begin(), files.end());
  } else {
    return notFound("pcd: no such file or folder " + dir);
  }
  if (files.empty()) return notFound("pcd: no .pcd files in " + dir);
  if (max_frames > 0 && static_cast<int64_t>(files.size()) > max_frames) files.resize(max_frames);

  SourceInfo info;
  info.kind = "pcd";
  info.path = dir;
  info.has_cloud = true;
  info.nominal_rate_hz = 1;
  std::vector<std::optional<Pose>> poses(files.size());
  const std::string pose_path = joinPath(dir, "poses.txt");
  if (fs::is_regular_file(pose_path, ec)) {
    ASSIGN_OR_RETURN(auto lines, readLines(pose_path));
    if (lines.size() < files.size()) {
      return invalidArgument(pose_path + ": " + std::to_string(lines.size()) + " poses for " +
                             std::to_string(files.size()) + " clouds");
    }
    for (size_t i = 0; i < files.size(); ++i) {
      ASSIGN_OR_RETURN(auto v,
                       parseNumbers(splitFields(lines[i].text), 0, pose_path, lines[i].number));
      if (v.size() != 8) {
        return invalidArgument(pose_path + ":" + std::to_string(lines[i].number) +
                               ": expected 'timestamp tx ty tz qx qy qz qw'");
      }
      poses[i] = poseFromTum({v.begin() + 1, v.end()});
    }
    info.has_ground_truth = true;
  }
  return SourcePtr(
      std::make_unique<PcdSource>(std::move(info), std::move(files), std::move(poses)));
}

}  // namespace flatland::sensors::internal
