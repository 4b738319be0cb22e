#include "core/bounded_queue.h"

#include <gtest/gtest.h>

#include <thread>

namespace flatland {
namespace {

TEST(BoundedQueueTest, DropsOldestWhenFullAndCounts) {
  BoundedQueue<int> q(2);
  EXPECT_TRUE(q.push(1));
  EXPECT_TRUE(q.push(2));
  EXPECT_TRUE(q.push(3));  // drops 1
  EXPECT_EQ(q.dropped(), 1u);
  EXPECT_EQ(q.size(), 2u);
  EXPECT_EQ(*q.pop(), 2);
  EXPECT_EQ(*q.pop(), 3);
}

TEST(BoundedQueueTest, CloseDrainsThenEnds) {
  BoundedQueue<int> q(4);
  q.push(7);
  q.close();
  EXPECT_FALSE(q.push(8));
  EXPECT_EQ(*q.pop(), 7);
  EXPECT_FALSE(q.pop().has_value());
}

TEST(BoundedQueueTest, ConsumerWakesForProducer) {
  BoundedQueue<int> q(1000);
  int sum = 0;
  std::thread consumer([&] {
    while (auto v = q.pop()) sum += *v;
  });
  for (int i = 1; i <= 100; ++i) q.push(i);
  q.close();
  consumer.join();
  EXPECT_EQ(q.dropped(), 0u);
  EXPECT_EQ(sum, 5050);
}

}  // namespace
}  // namespace flatland

namespace flatland {
namespace {

TEST(BoundedQueueTest, PushWaitLosesNothing) {
  BoundedQueue<int> q(2);
  int sum = 0;
  std::thread consumer([&] {
    while (auto v = q.pop()) sum += *v;
  });
  for (int i = 1; i <= 1000; ++i) ASSERT_TRUE(q.pushWait(i));
  q.close();
  consumer.join();
  EXPECT_EQ(q.dropped(), 0u);
  EXPECT_EQ(sum, 500500);
  EXPECT_FALSE(q.pushWait(1));  // closed
}

}  // namespace
}  // namespace flatland
