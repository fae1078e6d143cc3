#include "assembly/procedure.h"

#include "assembly/session.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

namespace loupe::assembly {
namespace {

// Counts to a target in two stages; throws at a chosen cycle; records transitions and stops.
class Counter : public Procedure {
 public:
  explicit Counter(int target, int throw_at = -1) : target_(target), throw_at_(throw_at) {}
  std::string name() const override { return "counter"; }
  int count = 0;
  int stops = 0;
  std::vector<std::string> transitions;

 protected:
  void do_step() override {
    if (count == throw_at_) throw std::runtime_error("sensor lost");
    enter_stage(count < target_ / 2 ? "first half" : "second half");
    if (++count == target_) succeed();
  }
  void on_stop() override { ++stops; }
  void on_transition(const std::string& what) override { transitions.push_back(what); }

 private:
  int target_;
  int throw_at_;
};

TEST(Procedure, StepsToSuccessThroughItsStages) {
  Counter c(4);
  EXPECT_EQ(c.state(), ProcedureState::kReady);
  while (!is_finished(c.step())) {
  }
  EXPECT_EQ(c.state(), ProcedureState::kSucceeded);
  EXPECT_EQ(c.steps(), 4);
  EXPECT_EQ(c.stops, 0);
  EXPECT_EQ(c.transitions,
            (std::vector<std::string>{"stage: first half", "stage: second half", "succeeded"}));
  EXPECT_EQ(c.step(), ProcedureState::kSucceeded);  // finished stays finished
  EXPECT_EQ(c.count, 4);
}

TEST(Procedure, PauseHoldsAndResumeContinues) {
  Counter c(3);
  c.step();
  c.pause();
  EXPECT_EQ(c.step(), ProcedureState::kPaused);
  EXPECT_EQ(c.count, 1);
  c.resume();
  c.step();
  EXPECT_EQ(c.count, 2);
}

TEST(Procedure, AbortStopsSafelyWithTheReason) {
  Counter c(10);
  c.step();
  c.abort("operator pressed stop");
  EXPECT_EQ(c.state(), ProcedureState::kAborted);
  EXPECT_EQ(c.reason(), "operator pressed stop");
  EXPECT_EQ(c.stops, 1);
  c.step();
  EXPECT_EQ(c.count, 1);
  c.abort("again");
  EXPECT_EQ(c.stops, 1);
  EXPECT_EQ(c.reason(), "operator pressed stop");
}

TEST(Procedure, AnExceptionFailsItWithTheMessage) {
  Counter c(10, 2);
  c.step();
  c.step();
  EXPECT_EQ(c.step(), ProcedureState::kFailed);
  EXPECT_EQ(c.reason(), "sensor lost");
  EXPECT_EQ(c.stops, 1);
  EXPECT_EQ(to_string(c.state()), std::string("failed"));
}

}  // namespace
}  // namespace loupe::assembly

namespace loupe::assembly {
namespace {

// A procedure whose cycle estimates an error and moves an axis by it, through the approver.
class Mover : public Procedure {
 public:
  std::string name() const override { return "mover"; }
  AxisTargets commanded;
  ProcedureLog* log = nullptr;

 protected:
  void do_step() override {
    enter_stage("align X");
    record_estimate(*log, "align X", {{"dx_um", 12.0}}, {}, std::nullopt);
    commanded = approved_targets({{"X", 0.012}}, "align X");
    succeed();
  }
};

class Answer : public MoveApprover {
 public:
  explicit Answer(MoveDecision d) : decision(std::move(d)) {}
  MoveDecision decide(const PendingMove& m) override {
    seen = m;
    return decision;
  }
  MoveDecision decision;
  PendingMove seen;
};

TEST(ProcedureMoves, TheApproverSeesTheEstimateAndItsEditIsCommanded) {
  Mover p;
  ProcedureLog log(nullptr, p);
  p.log = &log;
  Answer edit(MoveDecision{true, {{"X", 0.010}}, ""});
  p.set_move_approver(&edit);
  p.step();
  EXPECT_EQ(p.state(), ProcedureState::kSucceeded);
  EXPECT_EQ(edit.seen.why, "align X");
  EXPECT_EQ(edit.seen.targets, (AxisTargets{{"X", 0.012}}));
  EXPECT_EQ(edit.seen.estimate["errors"]["dx_um"], 12.0);
  EXPECT_EQ(p.commanded, (AxisTargets{{"X", 0.010}}));
  EXPECT_EQ(p.last_estimate()["what"], "align X");
  EXPECT_EQ(p.history().size(), 1u);
}

TEST(ProcedureMoves, ARejectionAbortsAndAnEditOfOtherAxesFails) {
  Mover rejected;
  ProcedureLog log(nullptr, rejected);
  rejected.log = &log;
  Answer no(MoveDecision{false, {}, "too far"});
  rejected.set_move_approver(&no);
  rejected.step();
  EXPECT_EQ(rejected.state(), ProcedureState::kAborted);
  EXPECT_NE(rejected.reason().find("too far"), std::string::npos) << rejected.reason();

  Mover wrong;
  ProcedureLog log2(nullptr, wrong);
  wrong.log = &log2;
  Answer other(MoveDecision{true, {{"Y", 0.01}}, ""});
  wrong.set_move_approver(&other);
  wrong.step();
  EXPECT_EQ(wrong.state(), ProcedureState::kFailed);
  EXPECT_NE(wrong.reason().find("axes differ"), std::string::npos) << wrong.reason();
}

}  // namespace
}  // namespace loupe::assembly
