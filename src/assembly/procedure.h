#pragma once
// A procedure is a step-able state machine (DESIGN.md): step() advances it by one control cycle
// and never blocks on the wall clock, so the same object runs headless in a loop, in a test on
// the simulated clock and in the GUI one frame at a time. It can be paused, resumed and aborted;
// once finished (succeeded, failed or aborted) it stays finished and says why.
//
// This is the one interface both papers' procedures run behind, for the workstation, `loupe run`
// and `loupe trials` alike: start/step, state and stage, the last estimate and its history, and
// the move a cycle is about to command (PendingMove), which a MoveApprover may accept, edit or
// reject before the stage moves. Without an approver every move is accepted (batch runs).
#include <Eigen/Core>
#include <functional>
#include <optional>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"

namespace loupe::assembly {

class ProcedureLog;

enum class ProcedureState { kReady, kRunning, kPaused, kSucceeded, kFailed, kAborted };

const char* to_string(ProcedureState state);
bool is_finished(ProcedureState state);

using AxisTargets = std::vector<std::pair<std::string, double>>;  // axis, absolute mm or rad

// A move a control cycle has computed from its measurement and is about to command.
struct PendingMove {
  std::string procedure, stage, why;
  int step = 0;
  AxisTargets targets;
  nlohmann::json estimate;  // the cycle's last estimate (see Procedure::last_estimate())
};

// A feature line of the last measurement, in a camera's full-image pixels, for the overlay:
// where the model predicted it and where the image showed it (found = false: not found).
struct FeatureLineShown {
  std::string camera, name;
  Eigen::Vector2d predicted_p1{0, 0}, predicted_p2{0, 0};
  bool found = false;
  Eigen::Vector2d found_p1{0, 0}, found_p2{0, 0};
};

struct MoveDecision {
  bool accept = true;
  AxisTargets targets;  // accepted targets: the pending ones or the operator's edit (same axes)
  std::string reason;   // why it was rejected
};

// Decides each pending move. Called on the thread that steps the procedure; it may block there
// (the workstation waits for the operator on its procedure worker), never on a UI thread.
class MoveApprover {
 public:
  virtual ~MoveApprover() = default;
  virtual MoveDecision decide(const PendingMove& move) = 0;
};

// A rejected move: the procedure stops (aborted, motion stopped) with the operator's reason.
class MoveRejected : public Error {
 public:
  using Error::Error;
};

class Procedure {
 public:
  virtual ~Procedure() = default;

  virtual std::string name() const = 0;
  // The stages in the order a successful run goes through them (the paper's outline), for a
  // checklist; empty when the procedure has none to show.
  virtual std::vector<std::string> checklist() const { return {}; }

  // One control cycle. Does nothing while paused or finished. An exception thrown by the
  // procedure's own cycle fails it with the exception's message (the caller's safe state is the
  // procedure's job: see on_stop()).
  ProcedureState step();

  void pause();
  void resume();
  // Stops at once: on_stop() runs, the state becomes kAborted with the reason.
  void abort(const std::string& reason);

  ProcedureState state() const { return state_; }
  // The stage being worked on ("coarse orientation", ...) and how many cycles ran so far.
  const std::string& stage() const { return stage_; }
  int steps() const { return steps_; }
  // Why it failed or was aborted; empty otherwise.
  const std::string& reason() const { return reason_; }

  // The last estimate ({"what", "stage", "step", "errors": {...}, "truth": {...} where known});
  // null before the first. history() holds every one, in order, for reports and plots.
  const nlohmann::json& last_estimate() const { return last_estimate_; }
  const std::vector<nlohmann::json>& history() const { return history_; }
  // The feature lines of the last measurement (empty for procedures that measure none).
  const std::vector<FeatureLineShown>& feature_lines() const { return feature_lines_; }

  // Not owned; null: every move is accepted. Set before stepping, from the stepping thread.
  void set_move_approver(MoveApprover* approver) { approver_ = approver; }
  // Called with every frame the procedure grabs (camera name, 8-bit image), on the stepping
  // thread: the workstation shows them while a procedure runs.
  using FrameObserver = std::function<void(const std::string& camera, const cv::Mat& image)>;
  void set_frame_observer(FrameObserver observer) { frame_observer_ = std::move(observer); }

 protected:
  // The cycle itself; calls enter_stage(), succeed() or fail() as it goes.
  virtual void do_step() = 0;
  // Bring the hardware to a safe state (stop motions, ...) when the procedure fails or is
  // aborted. The default does nothing.
  virtual void on_stop() {}
  // Called for every stage change, success and failure, so that sessions can log them.
  virtual void on_transition(const std::string& /*what*/) {}

  void enter_stage(const std::string& stage);
  void succeed();
  void fail(const std::string& reason);

  // Logs an estimate to the session (with the truth where the bench has one) and keeps it as the
  // last estimate and in the history.
  void record_estimate(ProcedureLog& log, const std::string& what, const nlohmann::json& errors,
                       const nlohmann::json& extra, const std::optional<nlohmann::json>& truth);
  // Asks the approver about a move; returns the targets to command. Throws MoveRejected.
  AxisTargets approved_targets(const AxisTargets& targets, const std::string& why);
  void show_feature_lines(std::vector<FeatureLineShown> lines) { feature_lines_ = std::move(lines); }
  void observe_frame(const std::string& camera, const cv::Mat& image) const {
    if (frame_observer_) frame_observer_(camera, image);
  }

 private:
  void finish(ProcedureState state, const std::string& reason);

  ProcedureState state_ = ProcedureState::kReady;
  std::string stage_;
  std::string reason_;
  int steps_ = 0;
  nlohmann::json last_estimate_;
  std::vector<nlohmann::json> history_;
  std::vector<FeatureLineShown> feature_lines_;
  MoveApprover* approver_ = nullptr;
  FrameObserver frame_observer_;
};

}  // namespace loupe::assembly
