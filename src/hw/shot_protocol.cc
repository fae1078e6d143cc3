#include "hw/shot_protocol.h"

#include <cstdio>
#include <cstdlib>
#include <vector>

#include "core/error.h"

namespace loupe::hw::shot {
namespace {

char sign_of(std::int64_t v) { return v < 0 ? '-' : '+'; }
char sign_of(Direction d) { return d == Direction::kPositive ? '+' : '-'; }

std::int64_t magnitude(std::int64_t pulses) {
  if (pulses > kMaxPulses || pulses < -kMaxPulses) {
    throw Error("SHOT protocol: " + std::to_string(pulses) + " pulses is beyond the controller's range (+-" +
                std::to_string(kMaxPulses) + ")");
  }
  return pulses < 0 ? -pulses : pulses;
}

// "+P1000", "-P500"
std::string pulses_field(std::int64_t pulses) {
  const std::int64_t m = magnitude(pulses);
  return std::string(1, sign_of(pulses)) + "P" + std::to_string(m);
}

char move_letter(MoveKind kind) { return kind == MoveKind::kRelative ? 'M' : 'A'; }

std::string speed_fields(const Speed& s) {
  const auto in_range = [](int v, int lo, int hi) { return v >= lo && v <= hi; };
  if (!in_range(s.slow_pps, 1, 500000) || !in_range(s.fast_pps, 1, 500000) || s.slow_pps > s.fast_pps ||
      !in_range(s.ramp_ms, 1, 1000)) {
    throw Error("SHOT protocol: speed S" + std::to_string(s.slow_pps) + " F" + std::to_string(s.fast_pps) + " R" +
                std::to_string(s.ramp_ms) +
                " is not one the controller takes (S and F in 1..500000 pulses/s with S <= F, R in 1..1000 ms)");
  }
  return "S" + std::to_string(s.slow_pps) + "F" + std::to_string(s.fast_pps) + "R" + std::to_string(s.ramp_ms);
}

std::vector<std::string_view> split(std::string_view text, char separator) {
  std::vector<std::string_view> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t end = text.find(separator, start);
    parts.push_back(text.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start));
    if (end == std::string_view::npos) return parts;
    start = end + 1;
  }
}

[[noreturn]] void bad_reply(std::string_view command, std::string_view reply, const std::string& expected) {
  throw Error("malformed reply `" + escaped(reply) + "` to " + std::string(command) + " (expected " + expected + ")");
}

// One position field of the status reply: an optional sign, padding spaces, then digits.
bool parse_position(std::string_view field, std::int64_t& pulses) {
  std::size_t i = 0;
  bool negative = false;
  if (i < field.size() && (field[i] == '+' || field[i] == '-')) negative = field[i++] == '-';
  while (i < field.size() && field[i] == ' ') ++i;
  const std::size_t digits = field.size() - i;
  if (digits == 0 || digits > 10) return false;
  std::int64_t value = 0;
  for (; i < field.size(); ++i) {
    if (field[i] < '0' || field[i] > '9') return false;
    value = value * 10 + (field[i] - '0');
  }
  pulses = negative ? -value : value;
  return true;
}

}  // namespace

bool Status::at_limit(int axis) const {
  check_axis(axis);
  return limits == Limits::kBoth || (axis == 1 ? limits == Limits::kAxis1 : limits == Limits::kAxis2);
}

int check_axis(int axis) {
  if (axis != 1 && axis != 2) {
    throw Error("SHOT protocol: axis " + std::to_string(axis) + " does not exist (the controller has axes 1 and 2)");
  }
  return axis;
}

Channel channel_of_axis(int axis) { return check_axis(axis) == 1 ? Channel::kAxis1 : Channel::kAxis2; }

char channel_letter(Channel channel) {
  switch (channel) {
    case Channel::kAxis1: return '1';
    case Channel::kAxis2: return '2';
    case Channel::kBoth: return 'W';
  }
  LOUPE_CHECK(false, "unknown SHOT channel");
}

std::string home_command(Channel channel) { return std::string("H:") + channel_letter(channel); }

std::string move_command(MoveKind kind, int axis, std::int64_t pulses) {
  return std::string(1, move_letter(kind)) + ":" + std::to_string(check_axis(axis)) + pulses_field(pulses);
}

std::string move_both_command(MoveKind kind, std::int64_t pulses1, std::int64_t pulses2) {
  return std::string(1, move_letter(kind)) + ":W" + pulses_field(pulses1) + pulses_field(pulses2);
}

std::string go_command() { return "G:"; }

std::string jog_command(int axis, Direction direction) {
  return "J:" + std::to_string(check_axis(axis)) + sign_of(direction);
}

std::string jog_both_command(Direction direction1, Direction direction2) {
  return std::string("J:W") + sign_of(direction1) + sign_of(direction2);
}

std::string stop_command(Channel channel) { return std::string("L:") + channel_letter(channel); }
std::string emergency_stop_command() { return "L:E"; }
std::string logical_origin_command(Channel channel) { return std::string("R:") + channel_letter(channel); }

std::string speed_command(int axis, const Speed& speed) {
  return "D:" + std::to_string(check_axis(axis)) + speed_fields(speed);
}

std::string speed_both_command(const Speed& speed1, const Speed& speed2) {
  return "D:W" + speed_fields(speed1) + speed_fields(speed2);
}

std::string status_command() { return "Q:"; }
std::string ready_command() { return "!:"; }
std::string version_command() { return "?:V"; }
std::string name_command() { return "?:N"; }

std::string format_position(std::int64_t pulses) {
  char field[16];
  std::snprintf(field, sizeof field, "%c%9lld", sign_of(pulses), static_cast<long long>(magnitude(pulses)));
  return field;
}

std::string format_status(const Status& s) {
  static constexpr char kLimitLetters[] = {'K', 'L', 'M', 'W'};
  return format_position(s.positions_pulses[0]) + "," + format_position(s.positions_pulses[1]) + "," +
         (s.ack1_ok ? 'K' : 'X') + "," + kLimitLetters[static_cast<int>(s.limits)] + "," + (s.busy ? 'B' : 'R');
}

Ack parse_ack(std::string_view reply) {
  if (reply == "OK") return Ack::kOk;
  if (reply == "NG") return Ack::kNg;
  bad_reply("a command", reply, "OK or NG");
}

Status parse_status(std::string_view reply) {
  static const std::string kExpected = "pos1,pos2,ACK1,ACK2,ACK3 such as `-      100,+     1000,K,K,R`";
  const auto fields = split(reply, ',');
  if (fields.size() != 5) bad_reply("Q:", reply, kExpected);
  Status s;
  for (int axis = 0; axis < 2; ++axis) {
    if (!parse_position(fields[axis], s.positions_pulses[axis])) bad_reply("Q:", reply, kExpected);
  }
  const auto one_of = [&](std::string_view field, std::string_view letters) {
    if (field.size() != 1 || letters.find(field[0]) == std::string_view::npos) bad_reply("Q:", reply, kExpected);
    return field[0];
  };
  s.ack1_ok = one_of(fields[2], "KX") == 'K';
  switch (one_of(fields[3], "KLMW")) {
    case 'K': s.limits = Limits::kNone; break;
    case 'L': s.limits = Limits::kAxis1; break;
    case 'M': s.limits = Limits::kAxis2; break;
    default: s.limits = Limits::kBoth; break;
  }
  s.busy = one_of(fields[4], "BR") == 'B';
  return s;
}

bool parse_busy(std::string_view reply) {
  if (reply == "B") return true;
  if (reply == "R") return false;
  bad_reply("!:", reply, "B or R");
}

std::string parse_identification(std::string_view reply) {
  bool printable = !reply.empty();
  for (const char c : reply) printable = printable && c >= 0x20 && c < 0x7f;
  if (!printable) bad_reply("?:", reply, "a printable, non-empty text");
  return std::string(reply);
}

std::string escaped(std::string_view text) {
  std::string out;
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte >= 0x20 && byte < 0x7f) {
      out += c;
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02X", byte);
      out += hex;
    }
  }
  return out;
}

}  // namespace loupe::hw::shot
