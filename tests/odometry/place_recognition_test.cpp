#include "odometry/place_recognition.h"

#include <gtest/gtest.h>

#include <random>

namespace flatland::odometry {
namespace {

// Places of distinct "landmarks": each place sees 150 of its own 300 landmark descriptors, each
// with a few bits flipped, as ORB descriptors of one corner seen twice differ.
class Places {
 public:
  explicit Places(int count) {
    for (int p = 0; p < count; ++p) {
      std::vector<OrbDescriptor> landmarks(300);
      for (auto& d : landmarks)
        for (auto& byte : d) byte = static_cast<uint8_t>(rng_());
      landmarks_.push_back(std::move(landmarks));
    }
  }
  std::vector<OrbDescriptor> observe(int place) {
    std::vector<OrbDescriptor> seen;
    std::uniform_int_distribution<int> pick(0, 299), bit(0, 255);
    for (int i = 0; i < 150; ++i) {
      OrbDescriptor d = landmarks_[place][pick(rng_)];
      for (int flip = 0; flip < 8; ++flip) {
        const int b = bit(rng_);
        d[b / 8] ^= static_cast<uint8_t>(1 << (b % 8));
      }
      seen.push_back(d);
    }
    return seen;
  }

 private:
  std::mt19937 rng_{11};
  std::vector<std::vector<OrbDescriptor>> landmarks_;
};

TEST(PlaceRecognitionTest, ARevisitRanksItsPlaceFirst) {
  Places world(40);
  PlaceRecognizer recognizer(1024);
  for (int p = 0; p < 40; ++p) recognizer.add(world.observe(p));
  EXPECT_EQ(recognizer.vocabularySize(), 1024u);
  int first = 0;
  for (int p = 0; p < 40; p += 3) {
    const size_t revisit = recognizer.add(world.observe(p));
    const auto matches = recognizer.query(revisit, 39, 3);
    ASSERT_EQ(matches.size(), 3u);
    EXPECT_GE(matches[0].score, matches[1].score);
    first += matches[0].place == static_cast<size_t>(p) ? 1 : 0;
  }
  EXPECT_GE(first, 13);  // of 14 revisits
}

TEST(PlaceRecognitionTest, NoAnswerBeforeAVocabularyOrForAnUnknownPlace) {
  Places world(4);
  PlaceRecognizer recognizer(64);
  for (int p = 0; p < 4; ++p) recognizer.add(world.observe(p));
  EXPECT_EQ(recognizer.vocabularySize(), 0u);  // learnt once 8 places are in
  EXPECT_TRUE(recognizer.query(3, 2, 3).empty());
  EXPECT_TRUE(recognizer.query(99, 2, 3).empty());
}

}  // namespace
}  // namespace flatland::odometry
