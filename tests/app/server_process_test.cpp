// Runs the real flatland-server as a process (as ./flatland demo does), talks to it over
// loopback, and stops it with SIGTERM.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <thread>

namespace {
namespace beast = boost::beast;
namespace http = beast::http;

std::string get(int port, const std::string& target) {
  boost::asio::io_context io;
  beast::tcp_stream stream(io);
  stream.connect({boost::asio::ip::make_address("127.0.0.1"), static_cast<uint16_t>(port)});
  http::request<http::empty_body> req{http::verb::get, target, 11};
  req.set(http::field::host, "127.0.0.1");
  http::write(stream, req);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(stream, buffer, res);
  return res.body();
}

TEST(ServerProcessTest, ServesStatusWhileReplayingAndStopsOnSigterm) {
  const std::string log = std::string(FLATLAND_BINARY_DIR) + "/server_process_test.log";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 2);
    const std::string server = std::string(FLATLAND_BINARY_DIR) + "/bin/flatland-server";
    const std::string config = std::string(FLATLAND_SOURCE_DIR) + "/config/default.yaml";
    const std::string worlds =
        std::string("source.worlds_dir=") + FLATLAND_SOURCE_DIR + "/config/worlds";
    execl(server.c_str(), server.c_str(), "--config", config.c_str(), "--set", "service.port=0",
          "--set", worlds.c_str(), "--max-frames", "40", nullptr);
    _exit(127);
  }
  // The port is in the log line "serving on http://127.0.0.1:PORT/".
  int port = 0;
  const std::regex serving(R"(serving on http://127\.0\.0\.1:(\d+)/)");
  for (int i = 0; i < 200 && port == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::ifstream in(log);
    std::string text((std::istreambuf_iterator<char>(in)), {});
    std::smatch m;
    if (std::regex_search(text, m, serving)) port = std::stoi(m[1]);
  }
  ASSERT_GT(port, 0) << "the server did not start";
  // 40 frames at the world's 30 Hz: within a few seconds all are processed, and the server
  // keeps serving after its source has ended.
  int64_t processed = 0;
  for (int i = 0; i < 300 && processed < 40; ++i) {  // generous: sanitizer builds are slow
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    processed =
        nlohmann::json::parse(get(port, "/api/v1/status"))["frames_processed"].get<int64_t>();
  }
  EXPECT_EQ(processed, 40);
  EXPECT_NE(get(port, "/metrics").find("flatland_frames_read_total 40"), std::string::npos);
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

}  // namespace
