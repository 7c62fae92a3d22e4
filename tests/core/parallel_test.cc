#include "smctune/core/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace smctune {
namespace {

TEST(ParallelFor, RunsEveryIndexExactlyOnceForAnyThreadCount) {
  for (int threads : {1, 2, 3, 8}) {
    for (int n : {0, 1, 2, 5, 64}) {
      std::vector<std::atomic<int>> calls(static_cast<std::size_t>(n));
      ParallelFor(n, threads, [&](int i) { ++calls[static_cast<std::size_t>(i)]; });
      for (int i = 0; i < n; ++i) EXPECT_EQ(calls[static_cast<std::size_t>(i)], 1) << n << " " << threads;
    }
  }
}

// Index 0 waits until every other index is done (up to 30 s): with a shared counter the other
// thread takes them all meanwhile; a static interleaved split would leave half of them queued
// behind index 0, which then runs them itself after the timeout.
TEST(ParallelFor, AThreadThatFinishesEarlyTakesTheNextIndex) {
  std::mutex mutex;
  std::condition_variable changed;
  int done = 0;
  std::vector<std::thread::id> owner(9);
  ParallelFor(9, 2, [&](int i) {
    std::unique_lock<std::mutex> lock(mutex);
    if (i == 0) changed.wait_for(lock, std::chrono::seconds(30), [&] { return done == 8; });
    owner[static_cast<std::size_t>(i)] = std::this_thread::get_id();
    if (i != 0) ++done;
    changed.notify_all();
  });
  int with_index_0 = 0;
  for (const auto& id : owner) with_index_0 += id == owner[0];
  EXPECT_EQ(with_index_0, 1);
}

TEST(ParallelFor, ANestedLoopRunsOnItsCallersThread) {
  std::atomic<int> total{0}, foreign{0};
  ParallelFor(4, 2, [&](int) {
    const auto me = std::this_thread::get_id();
    ParallelFor(3, 2, [&](int) {
      ++total;
      if (std::this_thread::get_id() != me) ++foreign;
    });
  });
  EXPECT_EQ(total, 12);
  EXPECT_EQ(foreign, 0);
}

TEST(ParallelFor, RethrowsTheFirstExceptionAfterEveryCallReturned) {
  std::atomic<int> finished{0};
  EXPECT_THROW(ParallelFor(20, 2,
                           [&](int i) {
                             if (i == 3) throw std::runtime_error("member 3");
                             ++finished;
                           }),
               std::runtime_error);
  EXPECT_EQ(finished, 19);
  // The pool is still usable.
  std::atomic<int> again{0};
  ParallelFor(10, 2, [&](int) { ++again; });
  EXPECT_EQ(again, 10);
}

TEST(ParallelFor, CallsFromSeveralThreadsAtOnceEachComplete) {
  std::atomic<int> total{0};
  std::vector<std::thread> callers;
  for (int c = 0; c < 4; ++c) {
    callers.emplace_back([&] {
      for (int rep = 0; rep < 50; ++rep) ParallelFor(7, 2, [&](int) { ++total; });
    });
  }
  for (auto& t : callers) t.join();
  EXPECT_EQ(total, 4 * 50 * 7);
}

// Two callers' loops run at the same time: the first loop's index waits for the second loop to
// begin (up to 5 s), which it never sees if the pool runs one loop after the other.
TEST(ParallelFor, LoopsOfTwoCallersRunAtTheSameTime) {
  std::mutex mutex;
  std::condition_variable changed;
  bool first_began = false, second_began = false, first_saw_it = false;
  std::thread first([&] {
    ParallelFor(2, 2, [&](int i) {
      if (i != 0) return;
      std::unique_lock<std::mutex> lock(mutex);
      first_began = true;
      changed.notify_all();
      first_saw_it = changed.wait_for(lock, std::chrono::seconds(5), [&] { return second_began; });
    });
  });
  std::thread second([&] {
    {  // the first loop's index is running (and waiting)
      std::unique_lock<std::mutex> lock(mutex);
      changed.wait_for(lock, std::chrono::seconds(5), [&] { return first_began; });
    }
    ParallelFor(2, 2, [&](int) {
      std::lock_guard<std::mutex> lock(mutex);
      second_began = true;
      changed.notify_all();
    });
  });
  first.join();
  second.join();
  EXPECT_TRUE(first_saw_it);
}

}  // namespace
}  // namespace smctune
