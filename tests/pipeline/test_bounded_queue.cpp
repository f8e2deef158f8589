// BoundedQueue, the queue between the live pipeline's stages: a waiting producer loses nothing
// and keeps order; a live producer drops the oldest and counts what it dropped.
#include <bisector/pipeline/bounded_queue.h>

#include <catch2/catch.hpp>

#include <chrono>
#include <thread>
#include <vector>

using namespace bisector;

TEST_CASE("bounded queue: waiting producer is lossless, live producer drops the oldest") {
  pipeline::BoundedQueue<int> lossless(2, pipeline::Backpressure::wait);
  std::thread producer([&] {
    for (int i = 0; i < 100; ++i) lossless.push(i);
    lossless.close();
  });
  std::vector<int> got;
  while (!lossless.closed_and_empty())
    if (auto v = lossless.pop(std::chrono::milliseconds(10))) got.push_back(*v);
  producer.join();
  REQUIRE(got.size() == 100);
  for (int i = 0; i < 100; ++i) CHECK(got[i] == i);

  pipeline::BoundedQueue<int> live(3, pipeline::Backpressure::drop_oldest);
  for (int i = 0; i < 10; ++i) live.push(i);
  CHECK(live.dropped() == 7);
  CHECK(*live.pop(std::chrono::milliseconds(0)) == 7);
}
