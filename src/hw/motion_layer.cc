#include "hw/motion_layer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <thread>
#include <sstream>

#include "core/log.h"
#include "core/units.h"

namespace loupe::hw {
namespace {

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

const char* unit(AxisKind kind) { return kind == AxisKind::kTranslation ? "mm" : "rad"; }

}  // namespace

void AxisLimits::check(const std::string& axis_name) const {
  const std::string who = "axis '" + axis_name + "' limits: ";
  if (!(soft_max > soft_min)) throw Error(who + "soft_max must exceed soft_min");
  if (!(max_step > 0)) throw Error(who + "max_step must be positive");
  if (!(max_speed > 0)) throw Error(who + "max_speed must be positive");
}

void MotionLayer::add_axis(std::shared_ptr<Axis> axis, const AxisLimits& limits) {
  const auto lock = hold();
  if (!axis) throw Error("motion layer: null axis");
  const std::string name = axis->name();
  if (axes_.count(name) != 0) throw Error("motion layer: duplicate axis '" + name + "'");
  limits.check(name);
  axes_[name] = {std::move(axis), limits};
  order_.push_back(name);
}

// Axes and their limits are fixed once added (before any other thread sees the layer); the lock
// guards the devices and the latched fault.
bool MotionLayer::has_axis(const std::string& name) const { return axes_.count(name) != 0; }
std::vector<std::string> MotionLayer::axis_names() const { return order_; }
const AxisLimits& MotionLayer::limits(const std::string& name) const { return entry(name).limits; }
AxisKind MotionLayer::kind(const std::string& name) const { return entry(name).axis->kind(); }

std::optional<std::string> MotionLayer::fault() const {
  std::lock_guard lock(fault_mutex_);
  return fault_;
}

void MotionLayer::latch(const std::string& fault) {
  std::lock_guard lock(fault_mutex_);
  if (!fault_) fault_ = fault;
}

MotionLayer::~MotionLayer() {
  // The stop threads own what they touch; waiting only keeps a test's process tidy.
  for (int i = 0; i < 200 && stops_in_flight_->load() > 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

MotionLayer::Entry& MotionLayer::entry(const std::string& name) {
  auto it = axes_.find(name);
  if (it == axes_.end()) {
    std::string list;
    for (const auto& n : order_) list += (list.empty() ? "" : ", ") + n;
    throw MotionRefused("no axis named '" + name + "' (axes: " + list + ")");
  }
  return it->second;
}

const MotionLayer::Entry& MotionLayer::entry(const std::string& name) const {
  return const_cast<MotionLayer*>(this)->entry(name);
}

void MotionLayer::refuse_if_faulted(const std::string& what) const {
  if (const auto f = fault()) throw MotionRefused(what + " refused: fault latched (" + *f + "); reset first");
}

void MotionLayer::move_to(const std::string& name, double position) {
  const auto lock = hold();
  Entry& e = entry(name);
  const std::string what = "axis '" + name + "': move to " + fmt(position) + " " + unit(e.axis->kind());
  refuse_if_faulted(what);
  if (!std::isfinite(position)) throw MotionRefused(what + " refused: not a finite position");
  if (position < e.limits.soft_min || position > e.limits.soft_max) {
    throw MotionRefused(what + " refused: outside the soft limits [" + fmt(e.limits.soft_min) + ", " +
                        fmt(e.limits.soft_max) + "]");
  }
  const AxisStatus s = e.axis->status();
  const double step = std::abs(position - s.target);
  if (step > e.limits.max_step) {
    throw MotionRefused(what + " refused: a step of " + fmt(step) + " exceeds the maximum " +
                        fmt(e.limits.max_step) + " per command");
  }
  e.axis->move_to(position);
  LOUPE_LOG(kDebug, what);
}

void MotionLayer::move_by(const std::string& name, double delta) {
  const auto lock = hold();
  const Entry& e = entry(name);
  move_to(name, e.axis->status().target + delta);
}

void MotionLayer::set_speed(const std::string& name, double speed) {
  const auto lock = hold();
  Entry& e = entry(name);
  const std::string what = "axis '" + name + "': speed " + fmt(speed) + " " + unit(e.axis->kind()) + "/s";
  refuse_if_faulted(what);
  if (!(speed > 0) || speed > e.limits.max_speed) {
    throw MotionRefused(what + " refused: outside (0, " + fmt(e.limits.max_speed) + "]");
  }
  e.axis->set_speed(speed);
}

void MotionLayer::stop(const std::string& name) {
  const auto lock = hold();
  entry(name).axis->stop();
}

void MotionLayer::stop_all_now(const std::string& fault) {
  // Every axis is told, and the fault latches, even when a device fails to answer: the failures
  // join the fault's reason instead of cutting the stop short.
  std::string failures;
  for (const auto& name : order_) {
    try {
      axes_[name].axis->emergency_stop();
    } catch (const std::exception& e) {
      failures += std::string(failures.empty() ? "" : "; ") + e.what();
    }
  }
  latch(fault + (failures.empty() ? "" : " (stopping failed: " + failures + ")"));
}

void MotionLayer::stop_without_lock(const std::string& fault, const std::vector<std::string>& skip) {
  // Latched first: the hung call, when it returns, and every later command are refused.
  latch(fault);
  struct Pending {
    std::mutex mutex;
    std::condition_variable done;
    int left = 0;
    std::string failures;
  };
  auto pending = std::make_shared<Pending>();
  std::vector<std::string> names;
  for (const auto& name : order_) {  // the axes are fixed once set up: no lock needed to list them
    if (std::find(skip.begin(), skip.end(), name) == skip.end()) names.push_back(name);
  }
  pending->left = static_cast<int>(names.size());
  for (const auto& name : names) {
    stops_in_flight_->fetch_add(1);
    std::thread([axis = axes_.at(name).axis, name, pending, in_flight = stops_in_flight_] {
      std::string failure;
      try {
        axis->emergency_stop();
      } catch (const std::exception& e) {
        failure = e.what();
      }
      {
        std::lock_guard lock(pending->mutex);
        if (!failure.empty()) pending->failures += (pending->failures.empty() ? "" : "; ") + failure;
        --pending->left;
      }
      pending->done.notify_all();
      in_flight->fetch_sub(1);
    }).detach();
  }
  std::unique_lock lock(pending->mutex);
  pending->done.wait_for(lock, std::chrono::seconds(1), [&] { return pending->left == 0; });
  std::string details;
  auto add = [&](const std::string& what) { details += (details.empty() ? "" : "; ") + what; };
  if (!skip.empty()) {
    std::string list;
    for (const auto& n : skip) list += (list.empty() ? "" : ", ") + n;
    add("not told: " + list);
  }
  if (pending->left > 0) add(std::to_string(pending->left) + " axes did not confirm within 1 s");
  if (!pending->failures.empty()) add("stopping failed: " + pending->failures);
  if (details.empty()) return;
  std::lock_guard fault_lock(fault_mutex_);
  if (fault_ && *fault_ == fault) *fault_ += " (" + details + ")";
}

void MotionLayer::emergency_stop(const std::string& reason) {
  // try_lock() in a loop rather than a timed mutex: ThreadSanitizer does not follow the
  // clock-based lock a timed mutex uses, and would see every later unlock as a race.
  std::unique_lock lock(mutex_, std::defer_lock);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(200);
  while (!lock.try_lock() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  if (lock.owns_lock()) {
    stop_all_now("emergency stop: " + reason);
  } else {
    stop_without_lock("emergency stop: " + reason + " (sent while a device call was in progress)", {});
  }
  LOUPE_LOG(kWarn, "motion layer: " << fault().value_or(""));
}

void MotionLayer::stop_around_hung_call(const std::string& reason, const std::vector<std::string>& hung_axes) {
  stop_without_lock("watchdog: " + reason, hung_axes);
  LOUPE_LOG(kError, "motion layer: " << fault().value_or(""));
}

void MotionLayer::report_fault(const std::string& reason) {
  const auto lock = hold();
  // A fault stops everything where it is, as the emergency stop does.
  stop_all_now(reason);
  LOUPE_LOG(kWarn, "motion layer: fault: " << reason);
}

void MotionLayer::poll() {
  const auto lock = hold();
  for (const auto& name : order_) {
    const AxisStatus s = axes_[name].axis->status();
    if (s.fault) report_fault("axis '" + name + "': " + (s.fault_reason.empty() ? "fault" : s.fault_reason));
    if (s.at_limit) report_fault("axis '" + name + "': limit switch at " + fmt(s.position));
  }
}

void MotionLayer::reset() {
  const auto lock = hold();
  for (const auto& name : order_) {
    const AxisStatus s = axes_[name].axis->status();
    if (s.fault) throw MotionRefused("reset refused: axis '" + name + "' still reports a fault");
  }
  std::lock_guard fault_lock(fault_mutex_);
  fault_.reset();
}

AxisStatus MotionLayer::status(const std::string& name) const {
  const auto lock = hold();
  return entry(name).axis->status();
}

bool MotionLayer::any_moving() const {
  const auto lock = hold();
  for (const auto& [name, e] : axes_) {
    if (e.axis->status().moving) return true;
  }
  return false;
}

double parse_motion_value(const std::string& text, AxisKind kind) {
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    throw Error("'" + text + "': expected a number with a unit (150um, 0.2mm, 0.5deg, 0.01rad)");
  }
  std::string u = text.substr(used);
  u.erase(0, u.find_first_not_of(' '));
  if (kind == AxisKind::kTranslation) {
    if (u == "um") return um_to_mm(value);
    if (u == "mm") return value;
  } else {
    if (u == "deg") return deg_to_rad(value);
    if (u == "rad") return value;
  }
  throw Error("'" + text + "': unit '" + u + "' does not fit a " +
              (kind == AxisKind::kTranslation ? "translation (um, mm)" : "rotation (deg, rad)") + " axis");
}

}  // namespace loupe::hw
