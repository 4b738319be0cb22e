// The control lease with a hand-driven clock: token checks, one holder, deadman and lease
// timeouts, disconnects.
#include "service/teleop_lease.h"

#include <gtest/gtest.h>

namespace flatland::service {
namespace {

using namespace std::chrono_literals;
using Clock = TeleopLease::Clock;

TEST(TokensEqualTest, ComparesWholeStrings) {
  EXPECT_TRUE(tokensEqual("secret", "secret"));
  EXPECT_FALSE(tokensEqual("secret", "secreT"));
  EXPECT_FALSE(tokensEqual("secret", "secret2"));
  EXPECT_FALSE(tokensEqual("", "x"));
  EXPECT_TRUE(tokensEqual("", ""));
}

TEST(TeleopLeaseTest, DisabledWithoutAToken) {
  TeleopLease lease("", 500ms, 2000ms);
  const Status refused = lease.command(1, "", Clock::now());
  EXPECT_EQ(refused.code(), StatusCode::kPermissionDenied);
  EXPECT_NE(refused.message().find("disabled"), std::string::npos);
}

TEST(TeleopLeaseTest, OneHolderDeadmanThenLeaseLapse) {
  TeleopLease lease("t0ken", 500ms, 2000ms);
  const auto t0 = Clock::now();
  EXPECT_TRUE(lease.stopped());  // nobody drives yet
  EXPECT_EQ(lease.command(1, "wrong", t0).code(), StatusCode::kPermissionDenied);
  ASSERT_TRUE(lease.command(1, "t0ken", t0).ok());
  EXPECT_EQ(lease.holder(), 1u);
  EXPECT_FALSE(lease.stopped());
  const Status second = lease.command(2, "t0ken", t0 + 100ms);
  EXPECT_EQ(second.code(), StatusCode::kFailedPrecondition);

  EXPECT_FALSE(lease.expire(t0 + 400ms));  // within the deadman timeout
  EXPECT_FALSE(lease.stopped());
  EXPECT_TRUE(lease.expire(t0 + 600ms));  // the deadman fires once
  EXPECT_FALSE(lease.expire(t0 + 700ms));
  EXPECT_TRUE(lease.stopped());
  EXPECT_EQ(lease.stopReason().rfind("deadman", 0), 0u);
  EXPECT_EQ(lease.holder(), 1u);  // stopped, but still the holder
  EXPECT_EQ(lease.command(2, "t0ken", t0 + 1500ms).code(), StatusCode::kFailedPrecondition);

  // Silent past the lease timeout: another client may take over.
  ASSERT_TRUE(lease.command(2, "t0ken", t0 + 2100ms).ok());
  EXPECT_EQ(lease.holder(), 2u);
  EXPECT_FALSE(lease.stopped());
}

TEST(TeleopLeaseTest, StopAndDisconnect) {
  TeleopLease lease("k", 500ms, 2000ms);
  const auto t0 = Clock::now();
  ASSERT_TRUE(lease.command(7, "k", t0).ok());
  lease.stop(8, "not the holder");  // ignored
  EXPECT_FALSE(lease.stopped());
  lease.stop(7, "operator stop");
  EXPECT_TRUE(lease.stopped());
  EXPECT_EQ(lease.stopReason(), "operator stop");
  ASSERT_TRUE(lease.command(7, "k", t0 + 100ms).ok());  // driving again
  lease.disconnect(7);
  EXPECT_FALSE(lease.holder().has_value());
  EXPECT_TRUE(lease.stopped());
  EXPECT_EQ(lease.stopReason(), "controller disconnected");
}

}  // namespace
}  // namespace flatland::service
