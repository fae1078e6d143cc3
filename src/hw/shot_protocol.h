#pragma once
// The SHOT command language of SIGMA KOKI (OptoSigma) two-axis stage controllers (SHOT-302GS,
// SHOT-702, GSC-02): pure functions that format commands and parse replies, without I/O, so
// that every string on the wire is unit-tested. Lines are sent without their CR LF here; the
// serial port adds and strips it.
//
// Commands name the axis as `1`, `2` or `W` (both). Positions and amounts are in controller
// pulses, at most kMaxPulses in magnitude (the 9-digit field of the status reply).
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace loupe::hw::shot {

enum class Channel { kAxis1, kAxis2, kBoth };
enum class Direction { kPositive, kNegative };
enum class MoveKind { kRelative /* M: */, kAbsolute /* A: */ };
// Which limit switches the controller reports (ACK2 of the status reply: K, L, M, W).
enum class Limits { kNone, kAxis1, kAxis2, kBoth };

constexpr std::int64_t kMaxPulses = 999'999'999;

// Speed of a move in pulses per second: start (slow) speed S, top (fast) speed F, and the
// acceleration/deceleration time R in milliseconds. The controllers accept S and F in
// 1..500000 with S <= F, and R in 1..1000.
struct Speed {
  int slow_pps = 500;
  int fast_pps = 5000;
  int ramp_ms = 200;
};

// The reply to `Q:`: "pos1,pos2,ACK1,ACK2,ACK3".
struct Status {
  std::array<std::int64_t, 2> positions_pulses{};
  bool ack1_ok = true;  // ACK1: K (the last command was accepted), X (command or parameter error)
  Limits limits = Limits::kNone;
  bool busy = false;    // ACK3: B (an axis is moving), R (ready)
  bool at_limit(int axis) const;  // axis 1 or 2
};

// Axis numbers in commands: 1 or 2; anything else throws loupe::Error.
int check_axis(int axis);
Channel channel_of_axis(int axis);
char channel_letter(Channel channel);  // '1', '2', 'W'

// Command formatting. Each throws loupe::Error for values the controller cannot take.
std::string home_command(Channel channel);                                    // "H:1", "H:W"
std::string move_command(MoveKind kind, int axis, std::int64_t pulses);      // "M:1+P1000"
std::string move_both_command(MoveKind kind, std::int64_t pulses1, std::int64_t pulses2);  // "M:W+P1000-P500"
std::string go_command();                                                     // "G:"
std::string jog_command(int axis, Direction direction);                       // "J:1+"
std::string jog_both_command(Direction direction1, Direction direction2);     // "J:W+-"
std::string stop_command(Channel channel);                                    // "L:1", "L:W"
std::string emergency_stop_command();                                         // "L:E"
std::string logical_origin_command(Channel channel);                          // "R:1", "R:W"
std::string speed_command(int axis, const Speed& speed);                      // "D:1S100F1000R200"
std::string speed_both_command(const Speed& speed1, const Speed& speed2);     // "D:WS..F..R..S..F..R.."
std::string status_command();                                                 // "Q:"
std::string ready_command();                                                  // "!:"
std::string version_command();                                                // "?:V"
std::string name_command();                                                   // "?:N"

// A position as the status reply writes it: sign, then the magnitude right-aligned in 9
// characters ("-      100", "+     1000").
std::string format_position(std::int64_t pulses);
std::string format_status(const Status& status);

// Reply parsing. Each throws loupe::Error quoting the reply (non-printable bytes escaped) when it
// is not what the command answers: garbled, truncated or empty.
enum class Ack { kOk, kNg };
Ack parse_ack(std::string_view reply);              // "OK" or "NG"
Status parse_status(std::string_view reply);        // the reply to Q:
bool parse_busy(std::string_view reply);            // the reply to !: ("B" busy, "R" ready)
std::string parse_identification(std::string_view reply);  // ?:V, ?:N: printable, non-empty

// `text` with bytes outside printable ASCII written as \xNN, for error messages.
std::string escaped(std::string_view text);

}  // namespace loupe::hw::shot
