#include "core/config.h"

#include <gtest/gtest.h>

#include <limits>

namespace flatland::config {
namespace {

struct Inner {
  double angle_deg = 15;
  std::vector<std::string> labels = {"ground"};
  template <typename F>
  void fields(F& f) {
    f("angle_deg", angle_deg);
    f("labels", labels);
  }
  Status validate() const { return requireInRange("angle_deg", angle_deg, 0, 90); }
};

struct Section {
  double cell_size_m = 0.1;
  int n_min = 5;
  bool enabled = true;
  std::string name = "x";
  Inner inner;
  template <typename F>
  void fields(F& f) {
    f("cell_size_m", cell_size_m);
    f("n_min", n_min);
    f("enabled", enabled);
    f("name", name);
    f("inner", inner);
  }
  Status validate() const { return requirePositive("cell_size_m", cell_size_m); }
};

struct Root {
  Section mapping;
  template <typename F>
  void fields(F& f) {
    f("mapping", mapping);
  }
};

Status load(const std::string& text, Root& root, std::vector<std::string> overrides = {}) {
  auto source = Source::fromString(text, "test.yaml");
  if (!source.ok()) return source.status();
  for (const auto& o : overrides) RETURN_IF_ERROR(source->applyOverride(o));
  return readConfig(*source, root);
}

TEST(ConfigTest, ReadsValuesAndKeepsDefaults) {
  Root root;
  ASSERT_TRUE(load("mapping:\n  cell_size_m: 0.05\n  inner:\n    labels: [a, b]\n", root).ok());
  EXPECT_DOUBLE_EQ(root.mapping.cell_size_m, 0.05);
  EXPECT_EQ(root.mapping.n_min, 5);
  EXPECT_EQ(root.mapping.inner.labels, (std::vector<std::string>{"a", "b"}));
}

TEST(ConfigTest, UnknownKeyNamesFileLineAndSuggestion) {
  Root root;
  const Status s = load("mapping:\n  cell_size_m: 0.05\n  cell_sise_m: 0.2\n", root);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(),
            "test.yaml:3: unknown key 'mapping.cell_sise_m' (did you mean 'mapping.cell_size_m'?)");
}

// A complex key threw from yaml-cpp and ended the process (found by fuzz_config).
TEST(ConfigTest, ANonScalarKeyIsANamedError) {
  Root root;
  const Status s = load("mapping:\n  ? [a, b]\n  : 3\n", root);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("mapping: a key must be a plain name"), std::string::npos)
      << s.message();
}

TEST(ConfigTest, UnknownSectionListsValidKeysWhenNothingIsClose) {
  Root root;
  const Status s = load("planner_zzz:\n  a: 1\n", root);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "test.yaml:1: unknown key 'planner_zzz' (valid keys: mapping)");
}

TEST(ConfigTest, WrongTypeNamesKey) {
  Root root;
  const Status s = load("mapping:\n  n_min: five\n  enabled: maybe\n", root);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("test.yaml:2: mapping.n_min: expected an integer, got 'five'"),
            std::string::npos)
      << s.message();
  EXPECT_NE(s.message().find("test.yaml:3: mapping.enabled: expected true or false"),
            std::string::npos)
      << s.message();
}

TEST(ConfigTest, ValidationNamesLineOfBadValue) {
  Root root;
  const Status s = load("mapping:\n  n_min: 3\n  inner:\n    angle_deg: 120\n", root);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "test.yaml:4: mapping.inner.angle_deg: must be in [0, 90], got 120");
}

TEST(ConfigTest, SectionMustBeAMapping) {
  Root root;
  const Status s = load("mapping: 3\n", root);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("mapping: expected a mapping of keys"), std::string::npos);
}

TEST(ConfigTest, SyntaxErrorNamesLine) {
  auto source = Source::fromString("mapping:\n  a: [1, 2\n", "bad.yaml");
  ASSERT_FALSE(source.ok());
  EXPECT_NE(source.status().message().find("bad.yaml:"), std::string::npos);
}

TEST(ConfigTest, OverridesApplyAndAreNamedInErrors) {
  Root root;
  ASSERT_TRUE(load("mapping:\n  cell_size_m: 0.05\n", root,
                   {"mapping.cell_size_m=0.2", "mapping.inner.labels=[x]"})
                  .ok());
  EXPECT_DOUBLE_EQ(root.mapping.cell_size_m, 0.2);
  EXPECT_EQ(root.mapping.inner.labels, std::vector<std::string>{"x"});

  Root bad;
  const Status s = load("mapping: {}\n", bad, {"mapping.cell_size_m=-1"});
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "--set mapping.cell_size_m=-1: mapping.cell_size_m: must be > 0, got -1");

  Root typo;
  const Status t = load("", typo, {"mapping.n_mn=4"});
  ASSERT_FALSE(t.ok());
  EXPECT_EQ(t.message(),
            "--set mapping.n_mn=4: unknown key 'mapping.n_mn' (did you mean 'mapping.n_min'?)");
}

TEST(ConfigTest, MalformedOverridesAreRejected) {
  auto source = Source::fromString("mapping: {cell_size_m: 1}\n", "t.yaml");
  ASSERT_TRUE(source.ok());
  EXPECT_FALSE(source->applyOverride("no_equals_sign").ok());
  EXPECT_FALSE(source->applyOverride("=3").ok());
  EXPECT_FALSE(source->applyOverride("mapping..x=3").ok());
  EXPECT_FALSE(source->applyOverride("mapping.cell_size_m.deeper=3").ok());
}

TEST(ConfigTest, ReportsAllErrorsAtOnce) {
  Root root;
  const Status s = load("mapping:\n  bogus: 1\n  n_min: x\n", root);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("bogus"), std::string::npos);
  EXPECT_NE(s.message().find("n_min"), std::string::npos);
}

TEST(ConfigTest, ToYamlRoundTrips) {
  Root root;
  root.mapping.cell_size_m = 0.25;
  root.mapping.inner.labels = {"level", "stairs"};
  Root again;
  ASSERT_TRUE(load(toYaml(root), again).ok());
  EXPECT_DOUBLE_EQ(again.mapping.cell_size_m, 0.25);
  EXPECT_EQ(again.mapping.inner.labels, root.mapping.inner.labels);
}

// Floats print in their shortest round-trip form: 0.05, not 0.050000000000000003.
TEST(ConfigTest, ToYamlPrintsTheShortestRoundTripDecimal) {
  Root root;
  root.mapping.cell_size_m = 0.05;
  root.mapping.inner.angle_deg = 15;
  const std::string yaml = toYaml(root);
  EXPECT_NE(yaml.find("cell_size_m: 0.05\n"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("angle_deg: 15.0\n"), std::string::npos) << yaml;
  for (double value : {0.1, 1e-7, 123456.789, 1.0 / 3, -2.5e300}) {
    const std::string text = detail::shortestDecimal(value);
    EXPECT_EQ(std::stod(text), value) << text;
    EXPECT_LE(text.size(), 24u) << text;
  }
  EXPECT_EQ(detail::shortestDecimal(std::numeric_limits<double>::infinity()), ".inf");
}

TEST(ConfigTest, EditDistance) {
  EXPECT_EQ(editDistance("kitten", "sitting"), 3u);
  EXPECT_EQ(editDistance("", "abc"), 3u);
  EXPECT_EQ(editDistance("same", "same"), 0u);
}

}  // namespace
}  // namespace flatland::config
