// Hostile and malformed input against one real flatland-server process while it maps: every
// request gets an answer naming what was wrong, and afterwards the server still answers and
// is still mapping (frames keep being processed). The in-process suites go deeper per layer
// (ws_bad_input_test, plan_json_test, http_server_test, config and dataset tests).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "flatland/client/client.h"
#include "server_process.h"

namespace flatland {
namespace {

using boost::beast::http::verb;
using flatland::testing::httpRequest;
using flatland::testing::ServerProcess;

struct HttpCase {
  const char* what;
  verb method;
  std::string target, body;
  int status;
  std::string says;  // the error names this
};

TEST(BadInputTest, HostileRequestsGetNamedErrorsAndTheServerKeepsMapping) {
  ServerProcess server("flat", 100000, {"--set", "service.control_token=secret"});
  ASSERT_GT(server.port(), 0);
  ASSERT_GE(server.waitForFrames(30), 30);

  const std::string long_query(9000, 'a');
  const std::string huge_body(2 << 20, ' ');
  const std::vector<HttpCase> http_cases = {
      {"path traversal", verb::get, "/../etc/passwd", "", 400, "'..'"},
      {"traversal inside a path", verb::get, "/assets/../../etc/passwd", "", 400, "'..'"},
      {"encoded traversal", verb::get, "/%2e%2e/%2e%2e/etc/passwd", "", 404, "no such file"},
      {"unknown API path", verb::get, "/api/v1/nothing", "", 404, "no such file"},
      {"unknown export format", verb::get, "/api/v1/map?format=xyz", "", 400, "format=flmap"},
      {"oversized request line", verb::get, "/api/v1/status?x=" + long_query, "", 413,
       "header limit"},
      {"wrong method", verb::delete_, "/api/v1/plan", "", 405, "method DELETE"},
      {"body too large", verb::post, "/api/v1/plan", huge_body, 413, "body limit"},
      {"empty body", verb::post, "/api/v1/plan", "", 400, "not valid JSON"},
      {"truncated JSON", verb::post, "/api/v1/plan", "{\"goal\": [3, 0", 400, "not valid JSON"},
      {"number out of range", verb::post, "/api/v1/plan", "{\"goal\": [1e999, 0, 0]}", 400,
       "not valid JSON"},
      {"array body", verb::post, "/api/v1/plan", "[1, 2, 3]", 400, "JSON object"},
      {"goal of the wrong type", verb::post, "/api/v1/plan", "{\"goal\": \"far\"}", 400,
       "'goal' must be an array of 3 numbers"},
      {"goal of two numbers", verb::post, "/api/v1/plan", "{\"goal\": [3, 0]}", 400, "'goal'"},
      {"aggressiveness out of range", verb::post, "/api/v1/plan",
       "{\"goal\": [3, 0, 0], \"aggressiveness\": 7}", 400, "'aggressiveness' must be within"},
      {"unknown field", verb::post, "/api/v1/plan", "{\"goal\": [3, 0, 0], \"speed\": 1}", 400,
       "unknown field 'speed'"},
      {"zero joystick direction", verb::post, "/api/v1/plan", "{\"direction\": [0, 0]}", 400,
       "direction"},
      {"start off the terrain", verb::post, "/api/v1/plan",
       "{\"goal\": [3, 0, 0], \"start\": {\"x\": 400, \"y\": 400, \"z\": 0, \"theta\": 0}}", 422,
       "start"},
      {"goal far outside the map", verb::post, "/api/v1/plan", "{\"goal\": [1e308, 0, 0]}", 422,
       "outside the mapped terrain"},
      {"start of the wrong shape", verb::post, "/api/v1/plan",
       "{\"goal\": [3, 0, 0], \"start\": [1, 2, 0, 0]}", 400, "'start' must be an object"},
  };
  for (const HttpCase& c : http_cases) {
    const auto res = httpRequest(server.port(), c.method, c.target, c.body);
    EXPECT_EQ(res.result_int(), c.status) << c.what << ": " << res.body();
    EXPECT_NE(res.body().find(c.says), std::string::npos) << c.what << ": " << res.body();
  }

  // Over the WebSocket, with the client library: plan requests and teleop commands that
  // cannot be honoured.
  auto client = client::Client::connect({server.wsUrl(), "", std::chrono::seconds(5), ""});
  ASSERT_TRUE(client.ok()) << client.status();
  struct PlanCase {
    const char* what;
    Eigen::Vector3d goal;
    double aggressiveness;
    std::string says;
  };
  const std::vector<PlanCase> plan_cases = {
      {"NaN goal", {NAN, 0, 0}, 0.5, "goal"},
      {"infinite goal", {INFINITY, 0, 0}, 0.5, "goal"},
      {"aggressiveness out of range", {3, 0, 0}, -2, "aggressiveness"},
      {"NaN aggressiveness", {3, 0, 0}, NAN, "aggressiveness"},
  };
  for (const PlanCase& c : plan_cases) {
    const auto plan = (*client)->requestPlan(c.goal, c.aggressiveness, std::chrono::seconds(10));
    ASSERT_FALSE(plan.ok()) << c.what;
    EXPECT_EQ(plan.status().code(), StatusCode::kInvalidArgument) << c.what;
    EXPECT_NE(plan.status().message().find(c.says), std::string::npos)
        << c.what << ": " << plan.status().message();
  }
  struct TeleopCase {
    const char* what;
    v1::TeleopCommand command;
    StatusCode code;
    std::string says;
  };
  std::vector<TeleopCase> teleop_cases(4);
  teleop_cases[0] = {"no control token", {}, StatusCode::kPermissionDenied, "token"};
  teleop_cases[0].command.set_direction_rad(0);
  teleop_cases[1] = {"wrong control token", {}, StatusCode::kPermissionDenied, "token"};
  teleop_cases[1].command.set_control_token("guess");
  teleop_cases[1].command.set_direction_rad(0);
  teleop_cases[2] = {"NaN direction", {}, StatusCode::kInvalidArgument, "direction"};
  teleop_cases[2].command.set_control_token("secret");
  teleop_cases[2].command.set_direction_rad(NAN);
  teleop_cases[3] = {
      "aggressiveness out of range", {}, StatusCode::kInvalidArgument, "aggressiveness"};
  teleop_cases[3].command.set_control_token("secret");
  teleop_cases[3].command.set_direction_rad(0);
  teleop_cases[3].command.set_aggressiveness(3);
  for (const TeleopCase& c : teleop_cases) {
    const auto answer = (*client)->teleop(c.command, std::chrono::seconds(10));
    ASSERT_FALSE(answer.ok()) << c.what;
    EXPECT_EQ(answer.status().code(), c.code) << c.what << ": " << answer.status().message();
    EXPECT_NE(answer.status().message().find(c.says), std::string::npos)
        << c.what << ": " << answer.status().message();
  }

  // Still serving, still mapping, and a good plan request still gets its plan.
  const int64_t before =
      nlohmann::json::parse(server.get("/api/v1/status"))["frames_processed"].get<int64_t>();
  const auto plan = (*client)->requestPlan({2, 0, 0}, 0.5, std::chrono::seconds(10));
  ASSERT_TRUE(plan.ok()) << plan.status();
  EXPECT_EQ(plan->status(), v1::PLAN_STATUS_SOLVED) << plan->message();
  EXPECT_GT(server.waitForFrames(before + 5), before);
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace flatland
