#include "core/config.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

namespace flatland::config {

namespace detail {

std::string shortestDecimal(double value) {
  if (std::isnan(value)) return ".nan";
  if (std::isinf(value)) return value > 0 ? ".inf" : "-.inf";
  std::array<char, 32> text{};
  const auto end = std::to_chars(text.data(), text.data() + text.size(), value).ptr;
  std::string out(text.data(), end);
  if (out.find_first_of(".e") == std::string::npos) out += ".0";
  return out;
}

}  // namespace detail

StatusOr<Source> Source::fromFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return notFound("cannot open config file '" + path + "'");
  std::stringstream text;
  text << in.rdbuf();
  return fromString(text.str(), path);
}

StatusOr<Source> Source::fromString(const std::string& text, std::string name) {
  Source source;
  source.name_ = std::move(name);
  try {
    source.root_ = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    return invalidArgument(source.name_ + ":" + std::to_string(e.mark.line + 1) +
                           ": YAML syntax error: " + e.msg);
  }
  if (source.root_.IsNull()) source.root_ = YAML::Node(YAML::NodeType::Map);
  if (!source.root_.IsMap()) {
    return invalidArgument(source.name_ + ": the top level must be a mapping of sections");
  }
  return source;
}

Status Source::applyOverride(std::string_view assignment) {
  const std::string origin = "--set " + std::string(assignment);
  const size_t eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    return invalidArgument(origin + ": expected section.key=value");
  }
  const std::string path(assignment.substr(0, eq));
  const std::string value_text(assignment.substr(eq + 1));
  std::vector<std::string> parts;
  std::stringstream ss(path);
  for (std::string part; std::getline(ss, part, '.');) {
    if (part.empty()) return invalidArgument(origin + ": empty key component in '" + path + "'");
    parts.push_back(part);
  }
  if (path.back() == '.') return invalidArgument(origin + ": key ends with '.'");

  YAML::Node value;
  try {
    value = YAML::Load(value_text);
  } catch (const YAML::ParserException& e) {
    return invalidArgument(origin + ": value is not valid YAML: " + e.msg);
  }
  YAML::Node cursor = root_;
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    if (!cursor.IsMap() && !cursor.IsNull()) {
      return invalidArgument(origin + ": '" + parts[i - 1] + "' is a value, not a section");
    }
    YAML::Node next = cursor[parts[i]];
    if (next.IsDefined() && !next.IsMap() && !next.IsNull()) {
      return invalidArgument(origin + ": '" + parts[i] + "' is a value, not a section");
    }
    cursor.reset(next);  // rebinds; plain assignment would overwrite the node's content
  }
  cursor[parts.back()] = value;
  override_origin_[path] = origin;
  return okStatus();
}

std::string Source::where(const YAML::Node& node, const std::string& path) const {
  // The longest overridden prefix of `path` (an override may set a whole section).
  for (std::string prefix = path; !prefix.empty();) {
    if (auto it = override_origin_.find(prefix); it != override_origin_.end()) return it->second;
    const size_t dot = prefix.find_last_of(".[");
    prefix = dot == std::string::npos ? std::string() : prefix.substr(0, dot);
  }
  if (node.IsDefined() && node.Mark().line >= 0) {
    return name_ + ":" + std::to_string(node.Mark().line + 1);
  }
  return name_;
}

namespace {
std::string formatValue(double value) {
  std::ostringstream os;
  os << value;
  return os.str();
}
}  // namespace

Status requirePositive(const std::string& key, double value) {
  if (value > 0) return okStatus();
  return fieldError(key, "must be > 0, got " + formatValue(value));
}

Status requireNonNegative(const std::string& key, double value) {
  if (value >= 0) return okStatus();
  return fieldError(key, "must be >= 0, got " + formatValue(value));
}

Status requireInRange(const std::string& key, double value, double lo, double hi) {
  if (value >= lo && value <= hi) return okStatus();
  return fieldError(key, "must be in [" + formatValue(lo) + ", " + formatValue(hi) + "], got " +
                             formatValue(value));
}

Status requireOneOf(const std::string& key, const std::string& value,
                    std::initializer_list<std::string_view> choices) {
  std::string list;
  for (auto c : choices) {
    if (c == value) return okStatus();
    list += (list.empty() ? "" : ", ") + std::string(c);
  }
  return fieldError(key, "must be one of " + list + ", got '" + value + "'");
}

Status firstError(std::initializer_list<Status> checks) {
  for (const auto& status : checks) {
    if (!status.ok()) return status;
  }
  return okStatus();
}

size_t editDistance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t substitution = diagonal + (a[i - 1] == b[j - 1] ? 0 : 1);
      diagonal = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, substitution});
    }
  }
  return row[b.size()];
}

namespace detail {

Status Errors::toStatus() const {
  if (lines_.empty()) return okStatus();
  std::string message;
  for (const auto& line : lines_) message += (message.empty() ? "" : "\n") + line;
  return invalidArgument(message);
}

std::string nearestKeyHint(const std::string& path, const std::string& key,
                           const std::vector<std::string>& known) {
  const std::string* best = nullptr;
  size_t best_distance = 0;
  for (const auto& candidate : known) {
    const size_t d = editDistance(key, candidate);
    if (!best || d < best_distance) {
      best = &candidate;
      best_distance = d;
    }
  }
  // Suggest only plausible typos: at most a third of the key's letters changed.
  if (!best || best_distance > std::max<size_t>(2, key.size() / 3)) {
    std::string all;
    for (const auto& k : known) all += (all.empty() ? "" : ", ") + k;
    return known.empty() ? "" : " (valid keys: " + all + ")";
  }
  return " (did you mean '" + (path.empty() ? "" : path + ".") + *best + "'?)";
}

std::string describeNode(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null:
      return "nothing";
    case YAML::NodeType::Scalar:
      return "'" + node.Scalar() + "'";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Undefined:
      return "nothing";
  }
  return "something else";
}

}  // namespace detail
}  // namespace flatland::config
