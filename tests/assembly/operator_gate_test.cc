// The operator's gate over a procedure's moves: Run mode passes them, Step mode holds the
// procedure's thread until the operator accepts (as planned or edited), rejects or cancels.
#include "assembly/operator_gate.h"

#include <gtest/gtest.h>

#include <chrono>
#include <future>
#include <thread>

namespace loupe::assembly {
namespace {

PendingMove move_of(double target) {
  PendingMove m;
  m.procedure = "test";
  m.why = "align X";
  m.targets = {{"X", target}};
  return m;
}

// Waits (bounded) until the gate shows a pending move.
bool wait_pending(const OperatorGate& gate) {
  for (int i = 0; i < 2000 && !gate.pending(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  return gate.pending().has_value();
}

TEST(OperatorGate, RunModeAcceptsAtOnceAndRemembersTheMove) {
  OperatorGate gate;
  const MoveDecision d = gate.decide(move_of(1.5));
  EXPECT_TRUE(d.accept);
  ASSERT_EQ(d.targets.size(), 1u);
  EXPECT_EQ(d.targets[0].second, 1.5);
  ASSERT_TRUE(gate.last_decided());
  EXPECT_EQ(gate.last_decided()->why, "align X");
  EXPECT_FALSE(gate.accept());  // nothing waits
}

TEST(OperatorGate, StepModeWaitsForTheOperatorsEdit) {
  OperatorGate gate;
  gate.set_mode(OperatorGate::Mode::kStep);
  auto decision = std::async(std::launch::async, [&] { return gate.decide(move_of(1.5)); });
  ASSERT_TRUE(wait_pending(gate));
  EXPECT_EQ(decision.wait_for(std::chrono::milliseconds(20)), std::future_status::timeout);
  EXPECT_TRUE(gate.accept(AxisTargets{{"X", 1.25}}));
  const MoveDecision d = decision.get();
  EXPECT_TRUE(d.accept);
  EXPECT_EQ(d.targets[0].second, 1.25);
  EXPECT_FALSE(gate.pending());
  EXPECT_EQ(gate.last_decided()->targets[0].second, 1.25);
}

TEST(OperatorGate, RejectAndCancelRefuseTheMove) {
  OperatorGate gate;
  gate.set_mode(OperatorGate::Mode::kStep);
  auto first = std::async(std::launch::async, [&] { return gate.decide(move_of(1.0)); });
  ASSERT_TRUE(wait_pending(gate));
  EXPECT_TRUE(gate.reject("too far"));
  const MoveDecision d = first.get();
  EXPECT_FALSE(d.accept);
  EXPECT_EQ(d.reason, "too far");

  auto second = std::async(std::launch::async, [&] { return gate.decide(move_of(1.0)); });
  ASSERT_TRUE(wait_pending(gate));
  gate.cancel("emergency stop");
  EXPECT_EQ(second.get().reason, "emergency stop");
  // Cancelled until rearmed, even in Run mode.
  gate.set_mode(OperatorGate::Mode::kRun);
  EXPECT_FALSE(gate.decide(move_of(1.0)).accept);
  gate.rearm();
  EXPECT_TRUE(gate.decide(move_of(1.0)).accept);
}

TEST(OperatorGate, SwitchingToRunLetsTheWaitingMoveGo) {
  OperatorGate gate;
  gate.set_mode(OperatorGate::Mode::kStep);
  auto d = std::async(std::launch::async, [&] { return gate.decide(move_of(2.0)); });
  ASSERT_TRUE(wait_pending(gate));
  gate.set_mode(OperatorGate::Mode::kRun);
  EXPECT_TRUE(d.get().accept);
}

}  // namespace
}  // namespace loupe::assembly
