// pcd: a folder of PCD clouds (organized or not), in file-name order, with an optional
// poses.txt (TUM format, one line per cloud) giving each cloud's T_W_C.
#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>

#include "sensors/internal/adapters.h"
#include "sensors/internal/dataset_io.h"

namespace flatland::sensors::internal {
namespace fs = std::filesystem;
namespace {

// PCL's reader trusts the header (PCL 1.13 crashes on some malformed ones, found by
// fuzz_datasets), so the header is checked first: the fields and their sizes, types and
// counts agree, WIDTH x HEIGHT = POINTS within kMaxPcdPoints, a known DATA kind, and a body
// that holds the points (binary: long enough; compressed: sizes that fit; ascii: POINTS rows of
// the right number of values).
constexpr uint64_t kMaxPcdPoints = 50'000'000;

Status checkPcdHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return notFound("cannot open PCD " + path);
  auto bad = [&path](const std::string& what) { return dataLoss("PCD " + path + ": " + what); };
  // PCD v0.7: these header lines, in this order, before the body.
  static constexpr std::array<const char*, 10> kKeys = {"VERSION", "FIELDS", "SIZE",   "TYPE",
                                                        "COUNT",   "WIDTH",  "HEIGHT", "VIEWPOINT",
                                                        "POINTS",  "DATA"};
  std::map<std::string, std::vector<std::string>> header;
  std::string line;
  size_t next_key = 0;
  while (next_key < kKeys.size() && std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> fields = splitFields(line);
    if (fields.empty() || fields[0] != kKeys[next_key])
      return bad(std::string("expected the ") + kKeys[next_key] + " line (PCD v0.7 header order)");
    fields.erase(fields.begin());
    header[kKeys[next_key++]] = std::move(fields);
  }
  if (next_key < kKeys.size()) return bad(std::string("no ") + kKeys[next_key] + " line");
  if (header["VERSION"].size() != 1 || header["VIEWPOINT"].size() != 7)
    return bad("VERSION needs one value and VIEWPOINT seven");
  const size_t n = header["FIELDS"].size();
  if (n == 0) return bad("FIELDS names no field");
  std::vector<std::string> counts =
      header.count("COUNT") ? header["COUNT"] : std::vector<std::string>(n, "1");
  if (header["SIZE"].size() != n || header["TYPE"].size() != n || counts.size() != n)
    return bad("FIELDS, SIZE, TYPE and COUNT list different numbers of fields");
  auto whole = [](const std::string& text, uint64_t max) -> std::optional<uint64_t> {
    if (text.empty() || text.size() > 12 ||
        !std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; }))
      return std::nullopt;
    const uint64_t value = std::stoull(text);
    return value <= max ? std::optional(value) : std::nullopt;
  };
  uint64_t point_bytes = 0;
  for (size_t i = 0; i < n; ++i) {
    const std::optional<uint64_t> size = whole(header["SIZE"][i], 8);
    const std::optional<uint64_t> count = whole(counts[i], 1 << 16);
    const std::string& type = header["TYPE"][i];
    if (!size || (*size != 1 && *size != 2 && *size != 4 && *size != 8))
      return bad("SIZE of " + header["FIELDS"][i] + " is not 1, 2, 4 or 8");
    if (type != "I" && type != "U" && type != "F") return bad("TYPE is not I, U or F");
    if (type == "F" && *size != 4 && *size != 8)
      return bad("SIZE of " + header["FIELDS"][i] + " is not 4 or 8 for a float");
    if (!count || *count == 0) return bad("COUNT of " + header["FIELDS"][i] + " is not positive");
    point_bytes += *size * *count;
  }
  const auto one = [&](const char* key) -> std::optional<uint64_t> {
    return header[key].size() == 1 ? whole(header[key][0], kMaxPcdPoints) : std::nullopt;
  };
  const std::optional<uint64_t> width = one("WIDTH"), height = one("HEIGHT"),
                                points = one("POINTS");
  if (!width || !height || !points || *width == 0 || *height == 0 || *width * *height != *points) {
    return bad("WIDTH x HEIGHT must equal POINTS (at most " + std::to_string(kMaxPcdPoints) + ")");
  }
  const std::vector<std::string>& data = header["DATA"];
  if (data.size() != 1 ||
      (data[0] != "ascii" && data[0] != "binary" && data[0] != "binary_compressed"))
    return bad("DATA is not ascii, binary or binary_compressed");
  const auto body_start = static_cast<uint64_t>(in.tellg());
  in.seekg(0, std::ios::end);
  const uint64_t body_bytes = static_cast<uint64_t>(in.tellg()) - body_start;
  in.seekg(static_cast<std::streamoff>(body_start));
  if (data[0] == "binary" && body_bytes < *points * point_bytes) {
    return bad("truncated: " + std::to_string(*points) + " points need " +
               std::to_string(*points * point_bytes) + " bytes");
  }
  if (data[0] == "binary_compressed") {
    uint32_t sizes[2];  // compressed, uncompressed
    if (!in.read(reinterpret_cast<char*>(sizes), sizeof sizes) ||
        sizes[0] > body_bytes - sizeof sizes || sizes[1] != *points * point_bytes)
      return bad("compressed body sizes disagree with the file and the header");
  }
  if (data[0] == "ascii") {
    uint64_t values = 0;  // per point
    for (const std::string& c : counts) values += std::stoull(c);
    uint64_t rows = 0;
    while (std::getline(in, line)) {
      if (line.empty() || line == "\r") continue;
      if (++rows > *points || splitFields(line).size() != values)
        return bad("ascii row " + std::to_string(rows) + " does not have " +
                   std::to_string(values) + " values");
    }
    if (rows < *points)
      return bad("truncated: " + std::to_string(rows) + " of " + std::to_string(*points) +
                 " ascii rows");
  }
  return okStatus();
}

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
    if (Status header = checkPcdHeader(path); !header.ok()) {
      failed_ = true;
      return header;
    }
    pcl::PCLPointCloud2 blob;
    int result = -1;
    try {
      result = pcl::io::loadPCDFile(path, blob);
    } catch (const std::exception& e) {
      failed_ = true;
      return dataLoss("cannot read PCD " + path + ": " + e.what());
    }
    const uint64_t points = uint64_t{blob.width} * blob.height;
    if (result < 0 || points == 0 || blob.data.size() < points * blob.point_step ||
        !hasField(blob, "x") || !hasField(blob, "y") || !hasField(blob, "z")) {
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
