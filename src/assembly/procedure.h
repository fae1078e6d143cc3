#pragma once
// A procedure is a step-able state machine (DESIGN.md): step() advances it by one control cycle
// and never blocks on the wall clock, so the same object runs headless in a loop, in a test on
// the simulated clock and in the GUI one frame at a time. It can be paused, resumed and aborted;
// once finished (succeeded, failed or aborted) it stays finished and says why.
#include <string>

namespace loupe::assembly {

enum class ProcedureState { kReady, kRunning, kPaused, kSucceeded, kFailed, kAborted };

const char* to_string(ProcedureState state);
bool is_finished(ProcedureState state);

class Procedure {
 public:
  virtual ~Procedure() = default;

  virtual std::string name() const = 0;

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

 private:
  void finish(ProcedureState state, const std::string& reason);

  ProcedureState state_ = ProcedureState::kReady;
  std::string stage_;
  std::string reason_;
  int steps_ = 0;
};

}  // namespace loupe::assembly
