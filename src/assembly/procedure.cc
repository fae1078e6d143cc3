#include "assembly/procedure.h"

#include <cmath>
#include <exception>
#include <set>

#include "assembly/session.h"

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
  } catch (const MoveRejected& e) {
    if (!is_finished(state_)) finish(ProcedureState::kAborted, e.what());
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

void Procedure::record_estimate(ProcedureLog& log, const std::string& what, const nlohmann::json& errors,
                                const nlohmann::json& extra, const std::optional<nlohmann::json>& truth) {
  nlohmann::json payload = extra.is_object() ? extra : nlohmann::json::object();
  payload["what"] = what;
  payload["errors"] = errors;
  log.log(record_kind::kEstimate, payload, truth);
  nlohmann::json h = {{"stage", stage()}, {"step", steps()}, {"what", what}, {"errors", errors}};
  if (truth) h["truth"] = *truth;
  history_.push_back(h);
  last_estimate_ = std::move(h);
}

AxisTargets Procedure::approved_targets(const AxisTargets& targets, const std::string& why) {
  if (approver_ == nullptr || targets.empty()) return targets;
  const PendingMove move{name(), stage_, why, steps_, targets, last_estimate_};
  MoveDecision d = approver_->decide(move);
  if (!d.accept) {
    throw MoveRejected("operator rejected the move (" + why + ")" + (d.reason.empty() ? "" : ": " + d.reason));
  }
  // An edit changes values, never which axes move.
  std::set<std::string> planned, edited;
  for (const auto& t : targets) planned.insert(t.first);
  for (const auto& t : d.targets) {
    if (!std::isfinite(t.second)) throw Error("edited move (" + why + "): axis '" + t.first + "' is not finite");
    edited.insert(t.first);
  }
  if (planned != edited) throw Error("edited move (" + why + "): the axes differ from the planned move's");
  return d.targets;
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
