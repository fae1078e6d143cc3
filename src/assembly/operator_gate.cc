#include "assembly/operator_gate.h"

namespace loupe::assembly {

void OperatorGate::set_mode(Mode mode) {
  std::lock_guard lock(mutex_);
  mode_ = mode;
  // Switching to Run lets a waiting move go as planned.
  if (mode == Mode::kRun && pending_ && !answer_) {
    answer_ = MoveDecision{true, pending_->targets, ""};
    answered_.notify_all();
  }
}

void OperatorGate::set_waiting_hook(std::function<void()> hook, std::chrono::milliseconds period) {
  std::lock_guard lock(mutex_);
  waiting_hook_ = std::move(hook);
  period_ = period;
}

OperatorGate::Mode OperatorGate::mode() const {
  std::lock_guard lock(mutex_);
  return mode_;
}

MoveDecision OperatorGate::decide(const PendingMove& move) {
  std::unique_lock lock(mutex_);
  if (cancelled_) return {false, {}, *cancelled_};
  if (mode_ == Mode::kRun) {
    last_ = move;
    return {true, move.targets, ""};
  }
  pending_ = move;
  answer_.reset();
  const auto done = [this] { return answer_.has_value() || cancelled_.has_value(); };
  while (!answered_.wait_for(lock, period_, done)) {
    if (!waiting_hook_) continue;
    const auto hook = waiting_hook_;
    lock.unlock();  // the operator may answer while the hook runs
    hook();
    lock.lock();
  }
  MoveDecision d = answer_ ? *answer_ : MoveDecision{false, {}, *cancelled_};
  last_ = pending_;
  if (d.accept) last_->targets = d.targets;
  pending_.reset();
  answer_.reset();
  return d;
}

std::optional<PendingMove> OperatorGate::pending() const {
  std::lock_guard lock(mutex_);
  return pending_;
}

std::optional<PendingMove> OperatorGate::last_decided() const {
  std::lock_guard lock(mutex_);
  return last_;
}

bool OperatorGate::accept(const std::optional<AxisTargets>& edited) {
  std::lock_guard lock(mutex_);
  if (!pending_ || answer_) return false;
  answer_ = MoveDecision{true, edited ? *edited : pending_->targets, ""};
  answered_.notify_all();
  return true;
}

bool OperatorGate::reject(const std::string& reason) {
  std::lock_guard lock(mutex_);
  if (!pending_ || answer_) return false;
  answer_ = MoveDecision{false, {}, reason};
  answered_.notify_all();
  return true;
}

void OperatorGate::cancel(const std::string& reason) {
  std::lock_guard lock(mutex_);
  cancelled_ = reason;
  answered_.notify_all();
}

void OperatorGate::rearm() {
  std::lock_guard lock(mutex_);
  cancelled_.reset();
  pending_.reset();
  answer_.reset();
  last_.reset();
}

}  // namespace loupe::assembly
