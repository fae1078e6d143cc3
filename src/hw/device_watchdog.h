#pragma once
// A watchdog over device calls. Every driver call bounds itself (a SHOT reply timeout, a camera's
// frame timeout); the watchdog is the second line, for a call that does not: a driver that
// ignores its timeout, a kernel call that never returns. Each call is watched for its limit (the
// driver's own timeout with a margin); one still in progress after it trips the watchdog, whose
// action runs once for it, on the watchdog's thread, naming the device and how long the call has
// taken, while the hung call stays where it is. The hardware bench's action stops the stages
// around the hung call and latches the fault (MotionLayer::stop_around_hung_call), so the
// procedure stops and says which device it was.
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>

namespace loupe::hw {

class DeviceWatchdog {
 public:
  using Action = std::function<void(const std::string& device, double seconds)>;
  explicit DeviceWatchdog(Action action, std::chrono::milliseconds check_interval = std::chrono::milliseconds(20));
  ~DeviceWatchdog();
  DeviceWatchdog(const DeviceWatchdog&) = delete;
  DeviceWatchdog& operator=(const DeviceWatchdog&) = delete;

  // A call in progress, watched until this object goes.
  class Watch {
   public:
    Watch(Watch&& other) noexcept;
    Watch& operator=(Watch&&) = delete;
    ~Watch();

   private:
    friend class DeviceWatchdog;
    struct State;
    Watch(std::shared_ptr<State> state, std::uint64_t id) : state_(std::move(state)), id_(id) {}
    std::shared_ptr<State> state_;
    std::uint64_t id_ = 0;
  };
  // `device` names it in the action ("camera 'C1'", "stage axis 'mx'").
  [[nodiscard]] Watch watch(const std::string& device, std::chrono::milliseconds limit);

  // How many calls tripped it so far.
  int trips() const;

 private:
  std::shared_ptr<Watch::State> state_;
  std::thread thread_;
};

}  // namespace loupe::hw
