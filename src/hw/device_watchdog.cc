#include "hw/device_watchdog.h"

#include <condition_variable>
#include <map>
#include <mutex>
#include <vector>

#include "core/error.h"
#include "core/log.h"

namespace loupe::hw {

using Clock = std::chrono::steady_clock;

struct DeviceWatchdog::Watch::State {
  struct Call {
    std::string device;
    Clock::time_point start, deadline;
    bool tripped = false;
  };
  std::mutex mutex;
  std::condition_variable wake;
  std::map<std::uint64_t, Call> calls;
  std::uint64_t next_id = 1;
  bool stopping = false;
  int trips = 0;
};

DeviceWatchdog::DeviceWatchdog(Action action, std::chrono::milliseconds check_interval)
    : state_(std::make_shared<Watch::State>()) {
  LOUPE_CHECK(action != nullptr, "a device watchdog needs an action");
  LOUPE_CHECK(check_interval.count() > 0, "the watchdog's check interval must be positive");
  thread_ = std::thread([state = state_, action = std::move(action), check_interval] {
    std::unique_lock lock(state->mutex);
    while (!state->stopping) {
      state->wake.wait_for(lock, check_interval);
      const auto now = Clock::now();
      std::vector<std::pair<std::string, double>> tripped;
      for (auto& [id, call] : state->calls) {
        if (call.tripped || now < call.deadline) continue;
        call.tripped = true;
        ++state->trips;
        tripped.push_back({call.device, std::chrono::duration<double>(now - call.start).count()});
      }
      // The action stops devices: never with the lock held, which the calls' ends need.
      lock.unlock();
      for (const auto& [device, seconds] : tripped) {
        try {
          action(device, seconds);
        } catch (const std::exception& e) {
          LOUPE_LOG(kError, "device watchdog: the action for " << device << " failed: " << e.what());
        }
      }
      lock.lock();
    }
  });
}

DeviceWatchdog::~DeviceWatchdog() {
  {
    std::lock_guard lock(state_->mutex);
    state_->stopping = true;
  }
  state_->wake.notify_all();
  thread_.join();
}

DeviceWatchdog::Watch DeviceWatchdog::watch(const std::string& device, std::chrono::milliseconds limit) {
  std::lock_guard lock(state_->mutex);
  const std::uint64_t id = state_->next_id++;
  const auto now = Clock::now();
  state_->calls[id] = {device, now, now + limit, false};
  return Watch(state_, id);
}

int DeviceWatchdog::trips() const {
  std::lock_guard lock(state_->mutex);
  return state_->trips;
}

DeviceWatchdog::Watch::Watch(Watch&& other) noexcept : state_(std::move(other.state_)), id_(other.id_) {}

DeviceWatchdog::Watch::~Watch() {
  if (!state_) return;
  std::lock_guard lock(state_->mutex);
  state_->calls.erase(id_);
}

}  // namespace loupe::hw
