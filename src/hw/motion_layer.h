#pragma once
// The one motion layer every stage command of loupe passes: soft limits per axis, a maximum step
// per command, speed limits and an emergency stop. A refused command throws MotionRefused saying
// why. A fault (emergency stop, an axis reporting a fault or a hit limit switch, a contact
// reported by the bench) latches: every later command is refused until reset().
//
// Thread safety: every method may be called from any thread (the workstation's UI thread sends
// the emergency stop while a worker steps a procedure); each holds the layer's lock for the
// duration of its own device calls only. Whoever steps the axes directly (the simulated world
// advancing its clock) holds the lock too, through hold().
//
// A device call that hangs holds the lock. So that it cannot hold up a stop, fault() never waits
// for the lock, and emergency_stop() that cannot have it within 200 ms (as the watchdog's stop,
// hw/device_watchdog.h) latches its fault at once and tells every other axis to stop without it,
// each on a thread of its own, waiting at most a second for them; the call in progress can send
// nothing after it returns, since the fault is latched.
#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "core/error.h"
#include "hw/axis.h"

namespace loupe::hw {

class MotionRefused : public Error {
 public:
  using Error::Error;
};

struct AxisLimits {
  double soft_min = -1e9;  // mm or rad
  double soft_max = 1e9;
  double max_step = 1e9;   // largest |target - current target| of one command
  double max_speed = 1e9;  // largest speed a command may set

  void check(const std::string& axis_name) const;
};

class MotionLayer {
 public:
  MotionLayer() = default;
  // Movable while it is being set up (no other thread uses it yet); the lock is not moved.
  MotionLayer(MotionLayer&& other) noexcept
      : axes_(std::move(other.axes_)), order_(std::move(other.order_)), fault_(std::move(other.fault_)) {}
  MotionLayer& operator=(MotionLayer&& other) noexcept {
    axes_ = std::move(other.axes_);
    order_ = std::move(other.order_);
    fault_ = std::move(other.fault_);
    return *this;
  }
  ~MotionLayer();  // waits (briefly) for stop threads still at work

  // Throws loupe::Error for a duplicate name or bad limits.
  void add_axis(std::shared_ptr<Axis> axis, const AxisLimits& limits);

  bool has_axis(const std::string& name) const;
  std::vector<std::string> axis_names() const;
  const AxisLimits& limits(const std::string& name) const;
  AxisKind kind(const std::string& name) const;

  // Absolute and relative moves; throw MotionRefused with the reason when refused.
  void move_to(const std::string& axis, double position);
  void move_by(const std::string& axis, double delta);
  void set_speed(const std::string& axis, double speed);
  void stop(const std::string& axis);

  // Stops every axis at once and latches a fault with the reason; never waits on a device call
  // in progress for more than 200 ms (see above).
  void emergency_stop(const std::string& reason);
  // The watchdog's stop (hw/device_watchdog.h): a device call has hung past its limit. Latches
  // `reason` and stops every axis but `hung_axes` (whose device is busy with the hung call)
  // without the layer's lock.
  void stop_around_hung_call(const std::string& reason, const std::vector<std::string>& hung_axes);
  // Stops every axis at once and latches a fault reported from outside the axes (a contact on
  // the simulated bench, say).
  void report_fault(const std::string& reason);
  // Looks at every axis's status and latches a fault if one reports a fault or a limit switch.
  void poll();
  std::optional<std::string> fault() const;
  // Clears a latched fault (the operator's decision); throws if an axis still reports one.
  void reset();

  AxisStatus status(const std::string& axis) const;
  bool any_moving() const;

  // The layer's lock, for code that touches the axes behind the layer's back (the simulated
  // world steps its stepper drives with it held). Recursive: the holder may call the layer.
  std::unique_lock<std::recursive_mutex> hold() const { return std::unique_lock(mutex_); }

 private:
  struct Entry {
    std::shared_ptr<Axis> axis;
    AxisLimits limits;
  };
  Entry& entry(const std::string& name);
  const Entry& entry(const std::string& name) const;
  void refuse_if_faulted(const std::string& what) const;
  void stop_all_now(const std::string& fault);
  // Latches `fault` unless one is latched already (the first fault is the one reported).
  void latch(const std::string& fault);
  void stop_without_lock(const std::string& fault, const std::vector<std::string>& skip);

  std::map<std::string, Entry> axes_;
  std::vector<std::string> order_;
  std::optional<std::string> fault_;  // guarded by fault_mutex_, never by mutex_ alone
  mutable std::mutex fault_mutex_;
  mutable std::recursive_mutex mutex_;
  // Stops sent without the lock still running (their threads hold the axes they stop).
  std::shared_ptr<std::atomic<int>> stops_in_flight_ = std::make_shared<std::atomic<int>>(0);
};

// Parses "150um", "-0.2 mm", "0.5deg", "0.01rad" into mm or rad; throws loupe::Error otherwise.
// The unit must suit the axis kind.
double parse_motion_value(const std::string& text, AxisKind kind);

}  // namespace loupe::hw
