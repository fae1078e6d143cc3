// The SHOT command language, string by string: what goes on the wire and how replies are read.
#include "hw/shot_protocol.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"

namespace loupe::hw::shot {
namespace {

using ::testing::HasSubstr;

TEST(ShotProtocol, FormatsHomeStopOriginAndQueries) {
  EXPECT_EQ(home_command(Channel::kAxis1), "H:1");
  EXPECT_EQ(home_command(Channel::kAxis2), "H:2");
  EXPECT_EQ(home_command(Channel::kBoth), "H:W");
  EXPECT_EQ(stop_command(Channel::kAxis1), "L:1");
  EXPECT_EQ(stop_command(Channel::kBoth), "L:W");
  EXPECT_EQ(emergency_stop_command(), "L:E");
  EXPECT_EQ(logical_origin_command(Channel::kAxis2), "R:2");
  EXPECT_EQ(logical_origin_command(Channel::kBoth), "R:W");
  EXPECT_EQ(go_command(), "G:");
  EXPECT_EQ(status_command(), "Q:");
  EXPECT_EQ(ready_command(), "!:");
  EXPECT_EQ(version_command(), "?:V");
  EXPECT_EQ(name_command(), "?:N");
}

TEST(ShotProtocol, FormatsMovesWithSignAndPulses) {
  EXPECT_EQ(move_command(MoveKind::kRelative, 1, 1000), "M:1+P1000");
  EXPECT_EQ(move_command(MoveKind::kRelative, 2, -500), "M:2-P500");
  EXPECT_EQ(move_command(MoveKind::kAbsolute, 1, 0), "A:1+P0");
  EXPECT_EQ(move_command(MoveKind::kAbsolute, 2, -kMaxPulses), "A:2-P999999999");
  EXPECT_EQ(move_both_command(MoveKind::kRelative, 1000, -500), "M:W+P1000-P500");
  EXPECT_EQ(move_both_command(MoveKind::kAbsolute, -1, 2), "A:W-P1+P2");
}

TEST(ShotProtocol, FormatsJogAndSpeed) {
  EXPECT_EQ(jog_command(1, Direction::kPositive), "J:1+");
  EXPECT_EQ(jog_command(2, Direction::kNegative), "J:2-");
  EXPECT_EQ(jog_both_command(Direction::kPositive, Direction::kNegative), "J:W+-");
  EXPECT_EQ(speed_command(1, {100, 1000, 200}), "D:1S100F1000R200");
  EXPECT_EQ(speed_both_command({100, 1000, 200}, {1, 500000, 1000}), "D:WS100F1000R200S1F500000R1000");
}

TEST(ShotProtocol, RefusesWhatTheControllerCannotTake) {
  EXPECT_THROW(move_command(MoveKind::kRelative, 3, 10), Error);
  EXPECT_THROW(move_command(MoveKind::kRelative, 0, 10), Error);
  EXPECT_THROW(move_command(MoveKind::kAbsolute, 1, kMaxPulses + 1), Error);
  EXPECT_THROW(move_both_command(MoveKind::kAbsolute, 0, -kMaxPulses - 1), Error);
  EXPECT_THROW(jog_command(3, Direction::kPositive), Error);
  EXPECT_THROW(speed_command(1, {2000, 1000, 200}), Error);  // slow above fast
  EXPECT_THROW(speed_command(1, {0, 1000, 200}), Error);
  EXPECT_THROW(speed_command(1, {100, 500001, 200}), Error);
  EXPECT_THROW(speed_command(1, {100, 1000, 1001}), Error);
  try {
    move_command(MoveKind::kRelative, 7, 1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("axis 7"));
  }
}

TEST(ShotProtocol, FormatsPositionsAsSignAndNineCharacters) {
  EXPECT_EQ(format_position(-100), "-      100");
  EXPECT_EQ(format_position(1000), "+     1000");
  EXPECT_EQ(format_position(0), "+        0");
  EXPECT_EQ(format_position(-kMaxPulses), "-999999999");
  EXPECT_THROW(format_position(kMaxPulses + 1), Error);
}

TEST(ShotProtocol, FormatsStatus) {
  Status s;
  s.positions_pulses = {-100, 1000};
  EXPECT_EQ(format_status(s), "-      100,+     1000,K,K,R");
  s.ack1_ok = false;
  s.limits = Limits::kAxis2;
  s.busy = true;
  EXPECT_EQ(format_status(s), "-      100,+     1000,X,M,B");
  s.limits = Limits::kAxis1;
  EXPECT_EQ(format_status(s).substr(22), "X,L,B");
  s.limits = Limits::kBoth;
  EXPECT_EQ(format_status(s).substr(22), "X,W,B");
}

TEST(ShotProtocol, ParsesStatus) {
  const Status s = parse_status("-      100,+     1000,K,K,R");
  EXPECT_EQ(s.positions_pulses[0], -100);
  EXPECT_EQ(s.positions_pulses[1], 1000);
  EXPECT_TRUE(s.ack1_ok);
  EXPECT_EQ(s.limits, Limits::kNone);
  EXPECT_FALSE(s.busy);
  EXPECT_FALSE(s.at_limit(1));

  const Status t = parse_status("+        0,-999999999,X,W,B");
  EXPECT_EQ(t.positions_pulses[0], 0);
  EXPECT_EQ(t.positions_pulses[1], -999999999);
  EXPECT_FALSE(t.ack1_ok);
  EXPECT_EQ(t.limits, Limits::kBoth);
  EXPECT_TRUE(t.busy);
  EXPECT_TRUE(t.at_limit(1));
  EXPECT_TRUE(t.at_limit(2));

  EXPECT_EQ(parse_status("+0,+0,K,L,R").limits, Limits::kAxis1);
  EXPECT_TRUE(parse_status("+0,+0,K,L,R").at_limit(1));
  EXPECT_FALSE(parse_status("+0,+0,K,L,R").at_limit(2));
  EXPECT_EQ(parse_status("+0,+0,K,M,R").limits, Limits::kAxis2);
  // Width and sign vary between firmware versions (a 10-character field, no '+'): accepted.
  EXPECT_EQ(parse_status("-       100,      1000,K,K,R").positions_pulses, (std::array<std::int64_t, 2>{-100, 1000}));
}

TEST(ShotProtocol, StatusRoundTrips) {
  Status s;
  s.positions_pulses = {123456789, -42};
  s.limits = Limits::kAxis1;
  s.busy = true;
  const Status back = parse_status(format_status(s));
  EXPECT_EQ(back.positions_pulses, s.positions_pulses);
  EXPECT_EQ(back.limits, s.limits);
  EXPECT_EQ(back.busy, s.busy);
  EXPECT_EQ(back.ack1_ok, s.ack1_ok);
}

TEST(ShotProtocol, RejectsMalformedStatus) {
  for (const char* bad : {"", "NG", "OK", "-      100,+     1000,K,K",      // truncated
                          "-      100,+     1000,K,K,R,R",                     // one field too many
                          "-      1x0,+     1000,K,K,R",                       // garbled digit
                          "-      100,+     1000,Z,K,R", "-      100,+     1000,K,Q,R",
                          "-      100,+     1000,K,K,X", "-      100,+     1000,KK,K,R",
                          "-      100,+      ,K,K,R",                          // no digits
                          "+- 100,+1,K,K,R", "+ 1 00,+1,K,K,R",
                          "+12345678901,+1,K,K,R",                             // 11 digits
                          "\x1a\x1e\x79\x1e"}) {
    EXPECT_THROW(parse_status(bad), Error) << "accepted `" << escaped(bad) << "`";
  }
  try {
    parse_status("-      1\x01");
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("`-      1\\x01`"));
    EXPECT_THAT(e.what(), HasSubstr("Q:"));
  }
}

TEST(ShotProtocol, ParsesAcksBusyAndIdentification) {
  EXPECT_EQ(parse_ack("OK"), Ack::kOk);
  EXPECT_EQ(parse_ack("NG"), Ack::kNg);
  for (const char* bad : {"", "O", "ok", "OK ", "NGX", "\x1a\x1e"}) EXPECT_THROW(parse_ack(bad), Error) << bad;
  EXPECT_TRUE(parse_busy("B"));
  EXPECT_FALSE(parse_busy("R"));
  for (const char* bad : {"", "BR", "b", "OK"}) EXPECT_THROW(parse_busy(bad), Error) << bad;
  EXPECT_EQ(parse_identification("SHOT-302GS"), "SHOT-302GS");
  EXPECT_THROW(parse_identification(""), Error);
  EXPECT_THROW(parse_identification("V\x7f"), Error);
}

TEST(ShotProtocol, EscapesUnprintableBytes) {
  EXPECT_EQ(escaped("OK"), "OK");
  EXPECT_EQ(escaped(std::string("\x1a\x00\xff", 3)), "\\x1A\\x00\\xFF");
}

}  // namespace
}  // namespace loupe::hw::shot
