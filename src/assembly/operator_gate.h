#pragma once
// The operator's say over a running procedure's moves (procedure.h's MoveApprover): in Run mode
// every move is accepted as it comes (and shown); in Step mode the procedure's thread waits at
// each move until the operator accepts it (as planned or edited), rejects it, or aborts. The
// operator's side (pending(), accept(), reject(), cancel()) is called from any other thread.
#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <optional>
#include <string>

#include "assembly/procedure.h"

namespace loupe::assembly {

class OperatorGate : public MoveApprover {
 public:
  enum class Mode { kRun, kStep };

  void set_mode(Mode mode);
  Mode mode() const;
  // Called every `period` on the procedure's thread while a move waits for the operator (the
  // workstation keeps its views live meanwhile). Set before the procedure runs.
  void set_waiting_hook(std::function<void()> hook, std::chrono::milliseconds period = std::chrono::milliseconds(100));

  // Blocks the calling (procedure) thread in Step mode until an answer or cancel().
  MoveDecision decide(const PendingMove& move) override;

  // The move waiting for the operator, if any.
  std::optional<PendingMove> pending() const;
  // The last move decided (accepted or rejected), for the display.
  std::optional<PendingMove> last_decided() const;
  // Answers the waiting move; false when none waits. `edited`: the same axes, new targets.
  bool accept(const std::optional<AxisTargets>& edited = std::nullopt);
  bool reject(const std::string& reason);
  // Rejects the waiting move and every later one with `reason` until rearm().
  void cancel(const std::string& reason);
  void rearm();

 private:
  mutable std::mutex mutex_;
  std::condition_variable answered_;
  Mode mode_ = Mode::kRun;
  std::optional<PendingMove> pending_, last_;
  std::optional<MoveDecision> answer_;
  std::optional<std::string> cancelled_;
  std::function<void()> waiting_hook_;
  std::chrono::milliseconds period_{100};
};

}  // namespace loupe::assembly
