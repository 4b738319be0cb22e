// YAML configuration onto typed structs.
//
// A config struct lists its keys once, in a `fields` template, and checks itself in
// `validate()`:
//
//   struct MapperConfig {
//     double cell_size_m = 0.1;
//     template <typename F> void fields(F& f) { f("cell_size_m", cell_size_m); }
//     Status validate() const;  // fieldError("cell_size_m", "must be > 0")
//   };
//
// `loadConfig` reads a file, applies `--set section.key=value` overrides, and fills the
// struct (nested structs, scalars, vectors). Unknown keys, wrong types and failed
// validation are errors that name the file, the line and the dotted key, and suggest the
// nearest valid key. All errors of a file are reported at once.
#pragma once

#include <yaml-cpp/yaml.h>

#include <concepts>
#include <initializer_list>
#include <map>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "core/status.h"

namespace flatland::config {

// An error about one key of a struct, for validate(); the loader adds file, line and path.
inline Status fieldError(std::string key, std::string why) {
  std::string message = key + ": " + why;
  return invalidArgument(std::move(message), std::move(key));
}

// Checks for validate(): OK, or a fieldError naming `key` and the rule it breaks.
Status requirePositive(const std::string& key, double value);
Status requireNonNegative(const std::string& key, double value);
Status requireInRange(const std::string& key, double value, double lo, double hi);  // inclusive
Status requireOneOf(const std::string& key, const std::string& value,
                    std::initializer_list<std::string_view> choices);
// The first non-OK status of `checks`, or OK.
Status firstError(std::initializer_list<Status> checks);

template <typename T>
concept ConfigStruct = requires(T t) {
  { t.validate() } -> std::same_as<Status>;
};

// The YAML tree of one config file with its overrides, and where every value came from.
class Source {
 public:
  // Parses `path`; a syntax error names the file and line.
  static StatusOr<Source> fromFile(const std::string& path);
  // Parses YAML text; `name` stands in for the file name in errors.
  static StatusOr<Source> fromString(const std::string& text, std::string name);

  // Applies "section.key=value" (value parsed as YAML). Errors name the override.
  Status applyOverride(std::string_view assignment);

  const YAML::Node& root() const { return root_; }
  // "file.yaml:12" or "--set a.b=1" for the value at dotted `path` found at `node`.
  std::string where(const YAML::Node& node, const std::string& path) const;

 private:
  std::string name_;
  YAML::Node root_;
  std::map<std::string, std::string> override_origin_;  // dotted path -> "--set ..."
};

// Levenshtein distance, for "did you mean" suggestions.
size_t editDistance(std::string_view a, std::string_view b);

namespace detail {

class Errors {
 public:
  void add(std::string line) { lines_.push_back(std::move(line)); }
  bool empty() const { return lines_.empty(); }
  Status toStatus() const;

 private:
  std::vector<std::string> lines_;
};

// Collects the key names of a struct's fields.
struct KeyCollector {
  std::vector<std::string> keys;
  template <typename T>
  void operator()(std::string_view key, T&) {
    keys.emplace_back(key);
  }
};

// " (did you mean 'path.best'?)", or the list of valid keys when nothing is close.
std::string nearestKeyHint(const std::string& path, const std::string& key,
                           const std::vector<std::string>& known);
std::string describeNode(const YAML::Node& node);

template <typename T>
struct IsVector : std::false_type {};
template <typename T>
struct IsVector<std::vector<T>> : std::true_type {};

class Reader {
 public:
  Reader(const Source& source, Errors& errors) : source_(source), errors_(errors) {}

  template <typename S>
  void readStruct(const YAML::Node& node, const std::string& path, S& out) {
    if (node && !node.IsNull() && !node.IsMap()) {
      errors_.add(source_.where(node, path) + ": " + path + ": expected a mapping of keys, got " +
                  describeNode(node));
      return;
    }
    KeyCollector collector;
    out.fields(collector);
    if (node && node.IsMap()) {
      for (const auto& item : node) {
        if (!item.first.IsScalar()) {  // "? [a, b]: ..." and the like (found by fuzz_config)
          errors_.add(source_.where(item.first, path) + ": " + path +
                      ": a key must be a plain name, got " + describeNode(item.first));
          continue;
        }
        const std::string key = item.first.as<std::string>();
        bool known = false;
        for (const auto& k : collector.keys) known = known || k == key;
        if (!known) {
          const std::string full = join(path, key);
          errors_.add(source_.where(item.first, full) + ": unknown key '" + full + "'" +
                      nearestKeyHint(path, key, collector.keys));
        }
      }
    }
    FieldVisitor visitor{*this, node, path};
    out.fields(visitor);
    if constexpr (ConfigStruct<S>) {
      if (Status status = out.validate(); !status.ok()) {
        const YAML::Node at =
            (node && node.IsMap() && node[status.subject()]) ? node[status.subject()] : node;
        errors_.add(source_.where(at, join(path, status.subject())) + ": " +
                    (path.empty() ? "" : path + ".") + status.message());
      }
    }
  }

 private:
  struct FieldVisitor {
    Reader& reader;
    const YAML::Node& node;
    const std::string& path;
    template <typename T>
    void operator()(std::string_view key, T& value) {
      if (!node || !node.IsMap()) return;
      const std::string k(key);
      const YAML::Node child = node[k];
      if (!child) return;  // absent: keep the default
      reader.readValue(child, join(path, k), value);
    }
  };

  static std::string join(const std::string& path, std::string_view key) {
    return path.empty() ? std::string(key) : path + "." + std::string(key);
  }

  template <typename T>
  void readValue(const YAML::Node& node, const std::string& path, T& out) {
    if constexpr (requires { out.fields(std::declval<KeyCollector&>()); }) {
      readStruct(node, path, out);
    } else if constexpr (IsVector<T>::value) {
      if (!node.IsSequence()) {
        errors_.add(source_.where(node, path) + ": " + path + ": expected a list, got " +
                    describeNode(node));
        return;
      }
      T values(node.size());
      for (size_t i = 0; i < node.size(); ++i) {
        readValue(node[i], path + "[" + std::to_string(i) + "]", values[i]);
      }
      out = std::move(values);
    } else {
      readScalar(node, path, out);
    }
  }

  template <typename T>
  void readScalar(const YAML::Node& node, const std::string& path, T& out) {
    static_assert(std::is_same_v<T, bool> || std::is_same_v<T, int> || std::is_same_v<T, int64_t> ||
                      std::is_same_v<T, double> || std::is_same_v<T, std::string>,
                  "config fields are bool, int, int64_t, double, std::string, vectors or structs");
    const char* expected = std::is_same_v<T, bool>          ? "true or false"
                           : std::is_same_v<T, std::string> ? "a string"
                           : std::is_floating_point_v<T>    ? "a number"
                                                            : "an integer";
    if (!node.IsScalar()) {
      errors_.add(source_.where(node, path) + ": " + path + ": expected " + expected + ", got " +
                  describeNode(node));
      return;
    }
    try {
      out = node.as<T>();
    } catch (const YAML::Exception&) {
      errors_.add(source_.where(node, path) + ": " + path + ": expected " + expected + ", got '" +
                  node.Scalar() + "'");
    }
  }

  const Source& source_;
  Errors& errors_;
};

// Writes a struct back to YAML (used by --print-config and the report).
// The shortest text that reads back as `value` ("0.05", not "0.050000000000000003"), with a
// ".0" on whole numbers so the YAML stays a float; YAML's .inf / .nan otherwise.
std::string shortestDecimal(double value);

struct Writer {
  YAML::Emitter& out;
  template <typename T>
  void operator()(std::string_view key, const T& value) {
    out << YAML::Key << std::string(key) << YAML::Value;
    write(value);
  }
  template <typename T>
  void write(const T& value) {
    if constexpr (requires { const_cast<T&>(value).fields(std::declval<KeyCollector&>()); }) {
      out << YAML::BeginMap;
      const_cast<T&>(value).fields(*this);
      out << YAML::EndMap;
    } else if constexpr (IsVector<T>::value) {
      out << YAML::Flow << YAML::BeginSeq;
      for (const auto& v : value) write(v);
      out << YAML::EndSeq;
    } else if constexpr (std::is_floating_point_v<T>) {
      out << shortestDecimal(static_cast<double>(value));
    } else {
      out << value;
    }
  }
};

}  // namespace detail

// Fills `out` from `source`. Returns every problem found, one per line.
template <typename S>
Status readConfig(const Source& source, S& out) {
  detail::Errors errors;
  detail::Reader(source, errors).readStruct(source.root(), "", out);
  return errors.toStatus();
}

// Loads `path`, applies `overrides` ("a.b=value"), fills `out`.
template <typename S>
Status loadConfig(const std::string& path, const std::vector<std::string>& overrides, S& out) {
  ASSIGN_OR_RETURN(Source source, Source::fromFile(path));
  for (const auto& assignment : overrides) RETURN_IF_ERROR(source.applyOverride(assignment));
  return readConfig(source, out);
}

// The struct as YAML text.
template <typename S>
std::string toYaml(const S& config) {
  YAML::Emitter out;
  detail::Writer{out}.write(config);
  return out.c_str();
}

}  // namespace flatland::config
