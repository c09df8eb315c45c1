#include "canopy/engine/clock.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "canopy/engine/host_context.h"

namespace canopy::engine {

using namespace canopy::format;
namespace {

using namespace std::chrono_literals;

TEST(ScaledClock, RunsSpeedTimesFasterFromASharedOrigin) {
  const auto origin = std::chrono::steady_clock::now() - 100ms;
  ScaledClock fast(origin, 10.0);
  ScaledClock also_fast(origin, 10.0);
  // 100 ms of real time since the origin is at least 1 s of simulated time, on both clocks.
  EXPECT_GE(fast.now(), 1s);
  EXPECT_LT(fast.now(), 60s);
  EXPECT_LT(also_fast.now() - fast.now(), 1s);
}

TEST(ScaledClock, SleepsOneTenthOfTheSimulatedTimeAtSpeedTen) {
  ScaledClock clock(std::chrono::steady_clock::now(), 10.0);
  WakeSignal wake;
  const auto real_start = std::chrono::steady_clock::now();
  EXPECT_FALSE(clock.sleepUntil(clock.now() + 500ms, wake));
  const auto real = std::chrono::steady_clock::now() - real_start;
  EXPECT_GE(real, 45ms);
  EXPECT_LT(real, 400ms);
}

TEST(ScaledClock, WakesEarlyWhenNotified) {
  ScaledClock clock(std::chrono::steady_clock::now(), 2.0);
  WakeSignal wake;
  wake.notify();
  EXPECT_TRUE(clock.sleepUntil(clock.now() + 10s, wake));
}

TEST(ScaledClock, WithoutAnOriginItStandsAtZeroUntilStarted) {
  ScaledClock clock(10.0);
  EXPECT_FALSE(clock.started());
  EXPECT_EQ(clock.now(), Duration{0});
  // A sleep lasts until the clock starts, then until its deadline: 500 ms simulated at 10x.
  WakeSignal wake;
  const auto real_start = std::chrono::steady_clock::now();
  std::thread starter([&] {
    std::this_thread::sleep_for(100ms);
    EXPECT_TRUE(clock.start(std::chrono::steady_clock::now()));
  });
  EXPECT_FALSE(clock.sleepUntil(500ms, wake));
  const auto real = std::chrono::steady_clock::now() - real_start;
  starter.join();
  EXPECT_GE(real, 100ms + 45ms);
  EXPECT_GE(clock.now(), 500ms);
  // The origin is given once.
  EXPECT_FALSE(clock.start(std::chrono::steady_clock::now() - 1h));
  EXPECT_LT(clock.now(), 1h);
}

TEST(ScaledClock, BeforeItsOriginItStandsAtZero) {
  ScaledClock clock(std::chrono::steady_clock::now() + 1h, 10.0);
  EXPECT_EQ(clock.now(), Duration{0});
}

TEST(ScaledClock, AWakeUpEndsASleepBeforeTheClockStarts) {
  ScaledClock clock(2.0);
  WakeSignal wake;
  std::thread waker([&] {
    std::this_thread::sleep_for(50ms);
    wake.notify();
  });
  EXPECT_TRUE(clock.sleepUntil(10s, wake));
  waker.join();
  EXPECT_FALSE(clock.started());
}

TEST(HostContext, IsSetOnceAndReadBySetting) {
  HostContext context;
  context.host = "r1";
  context.settings["sim.world"] = "/tmp/world.yaml";
  setHostContext(context);
  EXPECT_EQ(hostContext().host, "r1");
  EXPECT_EQ(hostContext().setting("sim.world"), "/tmp/world.yaml");
  EXPECT_FALSE(hostContext().setting("missing"));
  setHostContext({});
  EXPECT_TRUE(hostContext().host.empty());
}

}  // namespace
}  // namespace canopy::engine
