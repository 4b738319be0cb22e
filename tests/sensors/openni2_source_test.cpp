// openni2: without a camera (as on the test machines) the error names what was looked for
// and what was found; a recording that is not there is named. With a camera attached, its
// first frame has registered depth and colour.
#include <gtest/gtest.h>

#include <cmath>

#include "sensors/frame_source.h"

namespace flatland::sensors {
namespace {

StatusOr<std::unique_ptr<FrameSource>> open(const std::string& uri) {
  SourceConfig config;
  config.uri = uri;
  return openSource(config, SyntheticNoiseConfig{});
}

TEST(OpenNi2SourceTest, TheFirstDeviceOrAnErrorNamingWhatWasLookedFor) {
  auto source = open("openni2:");
  if (!source.ok()) {
    const std::string& message = source.status().message();
    EXPECT_EQ(source.status().code(), StatusCode::kNotFound) << message;
    EXPECT_NE(message.find("could not open the first RGB-D device"), std::string::npos) << message;
    EXPECT_NE(message.find("devices found: none"), std::string::npos) << message;
    EXPECT_NE(message.find("openni2:FILE.oni"), std::string::npos) << message;
    return;
  }
  std::printf("an OpenNI2 device is attached: reading its first frame\n");
  Frame frame;
  ASSERT_TRUE((*source)->next(frame).value());
  EXPECT_EQ(frame.depth.width(), frame.color.width());
  int valid = 0;
  for (int y = 0; y < frame.depth.height(); ++y)
    for (int x = 0; x < frame.depth.width(); ++x) valid += std::isfinite(frame.depth.at(x, y));
  EXPECT_GT(valid, frame.depth.width() * frame.depth.height() / 10);
}

TEST(OpenNi2SourceTest, ARecordingThatIsNotThereIsNamed) {
  auto source = open("openni2:/no/such/recording.oni");
  ASSERT_FALSE(source.ok());
  EXPECT_NE(source.status().message().find("could not open '/no/such/recording.oni'"),
            std::string::npos)
      << source.status();
}

}  // namespace
}  // namespace flatland::sensors
