#include "core/status.h"

#include <gtest/gtest.h>

namespace flatland {
namespace {

StatusOr<int> parsePositive(int v) {
  if (v <= 0) return invalidArgument("not positive: " + std::to_string(v), "v");
  return v;
}

Status doubleIt(int v, int& out) {
  ASSIGN_OR_RETURN(int x, parsePositive(v));
  out = 2 * x;
  RETURN_IF_ERROR(x > 100 ? outOfRange("too big") : okStatus());
  return okStatus();
}

TEST(StatusTest, OkAndErrors) {
  EXPECT_TRUE(okStatus().ok());
  const Status s = notFound("missing file");
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kNotFound);
  EXPECT_EQ(s.toString(), "NOT_FOUND: missing file");
  EXPECT_EQ(s.withContext("a.yaml:3").message(), "a.yaml:3: missing file");
  EXPECT_EQ(s.withSubject("k").subject(), "k");
}

TEST(StatusTest, MacrosPropagate) {
  int out = 0;
  EXPECT_TRUE(doubleIt(4, out).ok());
  EXPECT_EQ(out, 8);
  const Status bad = doubleIt(-1, out);
  EXPECT_EQ(bad.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(bad.subject(), "v");
  EXPECT_EQ(doubleIt(101, out).code(), StatusCode::kOutOfRange);
}

TEST(StatusTest, StatusOrHoldsValueOrError) {
  StatusOr<std::string> v = std::string("x");
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(*v, "x");
  StatusOr<std::string> e = dataLoss("truncated");
  EXPECT_FALSE(e.ok());
  EXPECT_EQ(e.status().code(), StatusCode::kDataLoss);
}

TEST(StatusDeathTest, CheckAbortsWithMessage) {
  EXPECT_DEATH(FLATLAND_CHECK(1 + 1 == 3, "arithmetic is broken"), "arithmetic is broken");
  StatusOr<int> e = internalError("boom");
  EXPECT_DEATH((void)e.value(), "boom");
}

}  // namespace
}  // namespace flatland
