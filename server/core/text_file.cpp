#include "core/text_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace flatland {
namespace {
std::string where(const std::string& path, int line) { return path + ":" + std::to_string(line); }
}  // namespace

StatusOr<std::vector<TextLine>> readLines(const std::string& path, bool skip_comments) {
  std::ifstream in(path);
  if (!in) return notFound("cannot open " + path);
  std::vector<TextLine> lines;
  std::string text;
  for (int number = 1; std::getline(in, text); ++number) {
    if (!text.empty() && text.back() == '\r') text.pop_back();
    if (skip_comments) {
      const size_t first = text.find_first_not_of(" \t");
      if (first == std::string::npos || text[first] == '#') continue;
    }
    lines.push_back({number, text});
  }
  return lines;
}

std::vector<std::string> splitFields(std::string_view line) {
  std::vector<std::string> fields;
  std::string current;
  for (char c : line) {
    if (c == ' ' || c == '\t' || c == ',') {
      if (!current.empty()) fields.push_back(std::move(current));
      current.clear();
    } else {
      current += c;
    }
  }
  if (!current.empty()) fields.push_back(std::move(current));
  return fields;
}

StatusOr<double> parseNumber(const std::string& field, const std::string& path, int line) {
  double value = 0;
  const char* end = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), end, value);
  if (ec != std::errc() || ptr != end) {
    return invalidArgument(where(path, line) + ": expected a number, got '" + field + "'");
  }
  return value;
}

StatusOr<std::vector<double>> parseNumbers(const std::vector<std::string>& fields, size_t first,
                                           const std::string& path, int line) {
  std::vector<double> values;
  for (size_t i = first; i < fields.size(); ++i) {
    ASSIGN_OR_RETURN(double v, parseNumber(fields[i], path, line));
    values.push_back(v);
  }
  return values;
}

StatusOr<Eigen::Matrix4d> readMatrixFile(const std::string& path, int rows) {
  ASSIGN_OR_RETURN(auto lines, readLines(path));
  std::vector<double> values;
  for (const auto& line : lines) {
    ASSIGN_OR_RETURN(auto numbers, parseNumbers(splitFields(line.text), 0, path, line.number));
    values.insert(values.end(), numbers.begin(), numbers.end());
  }
  if (values.size() != static_cast<size_t>(rows) * 4) {
    return invalidArgument(path + ": expected a " + std::to_string(rows) + "x4 matrix, got " +
                           std::to_string(values.size()) + " numbers");
  }
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < 4; ++c) T(r, c) = values[r * 4 + c];
  }
  if (!T.allFinite()) return invalidArgument(path + ": matrix has non-finite entries");
  return T;
}

Pose poseFromTum(const std::vector<double>& v) {
  return Pose(Eigen::Quaterniond(v[6], v[3], v[4], v[5]), Eigen::Vector3d(v[0], v[1], v[2]));
}

Status checkWritableFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return invalidArgument("is a folder");
  const std::string temp = path + ".tmp";
  const bool existed = std::filesystem::exists(temp, ec);
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) return permissionDenied("cannot create " + temp + ": " + std::strerror(errno));
  ::close(fd);
  if (!existed) ::unlink(temp.c_str());
  return okStatus();
}

Status writeFileAtomically(const std::string& path, const std::string& bytes) {
  const std::string temp = path + ".tmp";
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return notFound("cannot create " + temp + ": " + std::strerror(errno));
  size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd);
      return dataLoss("writing " + temp + " failed: " + why);
    }
    written += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) return dataLoss("cannot flush " + temp);
  if (std::rename(temp.c_str(), path.c_str()) != 0) {
    return dataLoss("cannot rename " + temp + " to " + path + ": " + std::strerror(errno));
  }
  const std::string dir = std::filesystem::path(path).parent_path().string();
  const int dir_fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);  // the rename itself survives a crash
    ::close(dir_fd);
  }
  return okStatus();
}

}  // namespace flatland
