#include "assembly/procedure.h"

#include <exception>

namespace loupe::assembly {

const char* to_string(ProcedureState state) {
  switch (state) {
    case ProcedureState::kReady: return "ready";
    case ProcedureState::kRunning: return "running";
    case ProcedureState::kPaused: return "paused";
    case ProcedureState::kSucceeded: return "succeeded";
    case ProcedureState::kFailed: return "failed";
    case ProcedureState::kAborted: return "aborted";
  }
  return "unknown";
}

bool is_finished(ProcedureState state) {
  return state == ProcedureState::kSucceeded || state == ProcedureState::kFailed ||
         state == ProcedureState::kAborted;
}

ProcedureState Procedure::step() {
  if (state_ == ProcedureState::kPaused || is_finished(state_)) return state_;
  state_ = ProcedureState::kRunning;
  ++steps_;
  try {
    do_step();
  } catch (const std::exception& e) {
    if (!is_finished(state_)) fail(e.what());
  }
  return state_;
}

void Procedure::pause() {
  if (!is_finished(state_)) state_ = ProcedureState::kPaused;
}

void Procedure::resume() {
  if (state_ == ProcedureState::kPaused) state_ = ProcedureState::kRunning;
}

void Procedure::abort(const std::string& reason) {
  if (!is_finished(state_)) finish(ProcedureState::kAborted, reason);
}

void Procedure::enter_stage(const std::string& stage) {
  if (stage == stage_) return;
  stage_ = stage;
  on_transition("stage: " + stage);
}

void Procedure::succeed() {
  if (!is_finished(state_)) {
    state_ = ProcedureState::kSucceeded;
    on_transition("succeeded");
  }
}

void Procedure::fail(const std::string& reason) {
  if (!is_finished(state_)) finish(ProcedureState::kFailed, reason);
}

void Procedure::finish(ProcedureState state, const std::string& reason) {
  state_ = state;
  reason_ = reason;
  try {
    on_stop();
  } catch (const std::exception& e) {
    reason_ += " (and bringing the bench to a safe state failed: " + std::string(e.what()) + ")";
  }
  on_transition(std::string(to_string(state)) + ": " + reason_);
}

}  // namespace loupe::assembly
