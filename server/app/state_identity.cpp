#include "app/state_identity.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/config.h"
#include "core/text_file.h"

namespace flatland::app {
namespace {

nlohmann::json identityOf(const AppConfig& config) {
  return {{"source", config.source.uri},
          {"pose_source", config.odometry.pose_source},
          {"mapping", config::toYaml(config.mapping)}};
}

// The first line of YAML text `a` that `b` lacks, trimmed: names the setting that differs.
std::string firstDifference(const std::string& a, const std::string& b) {
  std::istringstream in_a(a), in_b(b);
  for (std::string line_a, line_b; std::getline(in_a, line_a);) {
    if (!std::getline(in_b, line_b) || line_a != line_b)
      return line_a.substr(line_a.find_first_not_of(' '));
  }
  return "(its end)";
}

}  // namespace

Status checkStateIdentity(const std::string& dir, const AppConfig& config) {
  if (config.source.uri == "none") return okStatus();
  const std::string path = (std::filesystem::path(dir) / "identity.json").string();
  const nlohmann::json wanted = identityOf(config);
  std::ifstream in(path);
  if (!in) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    return writeFileAtomically(path, wanted.dump(2) + "\n");
  }
  const nlohmann::json stored = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (stored.is_discarded() || !stored.is_object())
    return dataLoss(path + " is not a state folder's identity (JSON): delete the folder");
  const std::string prefix = "state folder " + dir + " holds a map made ";
  const std::string fix = "; use another --state-dir, or delete this one to start afresh";
  if (stored.value("source", "") != wanted["source"])
    return failedPrecondition(prefix + "from source " + stored.value("source", "?") + ", not " +
                              config.source.uri + fix);
  if (stored.value("pose_source", "") != wanted["pose_source"])
    return failedPrecondition(prefix + "with odometry.pose_source " +
                              stored.value("pose_source", "?") + ", not " +
                              config.odometry.pose_source + fix);
  const std::string stored_mapping = stored.value("mapping", "");
  if (stored_mapping != wanted["mapping"])
    return failedPrecondition(prefix + "with other mapping settings (it had mapping." +
                              firstDifference(stored_mapping, wanted["mapping"]) + ")" + fix);
  return okStatus();
}

}  // namespace flatland::app
