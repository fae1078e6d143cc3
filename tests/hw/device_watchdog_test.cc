// The device watchdog and the motion layer's stop around a hung call: a call past its limit
// trips the watchdog once, naming the device; one that ends in time does not. While a device call
// hangs inside the motion layer, the emergency stop (the window's button, the watchdog) still
// stops every other axis within a second and latches, and fault() answers at once.
#include "hw/device_watchdog.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "hw/motion_layer.h"
#include "hw/watched_devices.h"

namespace loupe::hw {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// An axis whose move can be made to hang until released; counts its emergency stops.
class HangingAxis : public Axis {
 public:
  explicit HangingAxis(std::string name) : name_(std::move(name)) {}
  std::string name() const override { return name_; }
  AxisKind kind() const override { return AxisKind::kTranslation; }
  void move_to(double position) override {
    std::unique_lock lock(mutex_);
    if (hang_) {
      hanging_ = true;
      released_.wait(lock, [&] { return !hang_; });
      hanging_ = false;
    }
    target_ = position;
  }
  void stop() override {}
  void emergency_stop() override { ++emergency_stops; }
  AxisStatus status() const override {
    std::lock_guard lock(mutex_);
    AxisStatus s;
    s.position = s.target = target_;
    return s;
  }
  void hang_next_move() {
    std::lock_guard lock(mutex_);
    hang_ = true;
  }
  bool hanging() const {
    std::lock_guard lock(mutex_);
    return hanging_;
  }
  void release() {
    {
      std::lock_guard lock(mutex_);
      hang_ = false;
    }
    released_.notify_all();
  }
  std::atomic<int> emergency_stops{0};

 private:
  std::string name_;
  mutable std::mutex mutex_;
  std::condition_variable released_;
  bool hang_ = false, hanging_ = false;
  double target_ = 0;
};

TEST(DeviceWatchdog, ACallPastItsLimitTripsItOnceNamingTheDevice) {
  std::mutex m;
  std::vector<std::string> trips;
  DeviceWatchdog watchdog([&](const std::string& device, double s) {
    std::lock_guard lock(m);
    trips.push_back(device + " " + std::to_string(s >= 0.1));
  });
  {
    const auto quick = watchdog.watch("camera 'C1'", 500ms);
    std::this_thread::sleep_for(50ms);
  }
  {
    const auto slow = watchdog.watch("stage axis 'mx'", 100ms);
    std::this_thread::sleep_for(400ms);
  }
  std::this_thread::sleep_for(100ms);
  std::lock_guard lock(m);
  EXPECT_EQ(trips, (std::vector<std::string>{"stage axis 'mx' 1"}));
  EXPECT_EQ(watchdog.trips(), 1);
}

class HungCall : public ::testing::Test {
 protected:
  HungCall() {
    for (const char* n : {"mx", "my", "mz"}) {
      axes_[n] = std::make_shared<HangingAxis>(n);
      motion_.add_axis(axes_[n], AxisLimits{});
    }
  }
  // Starts a move of mx that hangs inside the motion layer (which holds its lock meanwhile).
  void hang_mx() {
    axes_["mx"]->hang_next_move();
    mover_ = std::thread([this] {
      try {
        motion_.move_to("mx", 0.5);
      } catch (const Error& e) {
        mover_error_ = e.what();
      }
    });
    while (!axes_["mx"]->hanging()) std::this_thread::sleep_for(1ms);
  }
  void TearDown() override {
    axes_["mx"]->release();
    if (mover_.joinable()) mover_.join();
  }
  MotionLayer motion_;
  std::map<std::string, std::shared_ptr<HangingAxis>> axes_;
  std::thread mover_;
  std::string mover_error_;
};

TEST_F(HungCall, TheEmergencyStopStillStopsTheOtherAxesAndLatches) {
  hang_mx();
  const auto start = Clock::now();
  motion_.emergency_stop("operator");
  EXPECT_LT(seconds_since(start), 1.5);
  EXPECT_EQ(axes_["my"]->emergency_stops, 1);
  EXPECT_EQ(axes_["mz"]->emergency_stops, 1);
  // fault() does not wait for the hung call.
  ASSERT_TRUE(motion_.fault());
  EXPECT_THAT(*motion_.fault(), HasSubstr("emergency stop: operator (sent while a device call was in progress"));
  axes_["mx"]->release();
  mover_.join();
  EXPECT_THROW(motion_.move_to("my", 0.1), MotionRefused);
}

TEST_F(HungCall, TheWatchdogStopsAroundTheHungAxisAndNamesIt) {
  std::atomic<bool> acted{false};
  DeviceWatchdog watchdog([&](const std::string& device, double) {
    motion_.stop_around_hung_call(device + " gave no answer", {"mx"});
    acted = true;
  });
  WatchedAxis watched(axes_["mx"], watchdog, 200ms);
  axes_["mx"]->hang_next_move();
  std::thread call([&] { watched.move_to(1.0); });
  const auto start = Clock::now();
  // The fault latches first (so that nothing more is sent), then the other axes are told.
  while (!motion_.fault() && seconds_since(start) < 5) std::this_thread::sleep_for(1ms);
  EXPECT_GT(seconds_since(start), 0.15);
  while (!acted && seconds_since(start) < 5) std::this_thread::sleep_for(1ms);
  ASSERT_TRUE(motion_.fault());
  EXPECT_THAT(*motion_.fault(), HasSubstr("watchdog: stage axis 'mx' gave no answer (not told: mx)"));
  EXPECT_EQ(axes_["mx"]->emergency_stops, 0);  // busy with the hung call
  EXPECT_EQ(axes_["my"]->emergency_stops, 1);
  EXPECT_EQ(axes_["mz"]->emergency_stops, 1);
  axes_["mx"]->release();
  call.join();
}

}  // namespace
}  // namespace loupe::hw
