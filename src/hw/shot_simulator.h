#pragma once
// A SIGMA KOKI SHOT controller (two axes) simulated in-process on a pseudo-terminal, so that the
// real driver (SerialPort + ShotController) is tested over a real tty: clients open
// device_path() (e.g. /dev/pts/5) as they would /dev/ttyUSB0.
//
// Motion: an accepted G: or H: moves the axes at their top (F) speed, over wall-clock time or, with
// `manual_clock`, only when advance_time() is called; Q: and !: report busy until they arrive.
// Hard limit switches stop an axis where they are and show in ACK2; soft limits make the
// controller refuse (NG) a move whose target lies beyond them. Commands that move an axis
// that is already moving answer NG.
//
// Fault injection (what a cable, a wrong baud rate or a confused controller does): answer NG,
// garble the reply, cut it short, or stay silent, for the next command or for every one. A
// command whose reply is garbled, truncated or lost is still carried out (only the line is bad);
// one answered NG is not.
#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hw/shot_protocol.h"

namespace loupe::hw {

struct ShotSimulatorOptions {
  std::string name = "SHOT-302GS";  // the reply to ?:N
  std::string version = "V2.04";    // the reply to ?:V
  shot::Speed speed;                // initial speed of both axes (D: changes it)
  // Hard limit switches per axis, in pulses from the mechanical origin: motion stops there.
  std::array<std::int64_t, 2> negative_limit_pulses{-shot::kMaxPulses, -shot::kMaxPulses};
  std::array<std::int64_t, 2> positive_limit_pulses{shot::kMaxPulses, shot::kMaxPulses};
  // Soft limits in pulses from the mechanical origin: moves targeting beyond them answer NG.
  std::array<std::optional<std::int64_t>, 2> soft_negative_limit_pulses;
  std::array<std::optional<std::int64_t>, 2> soft_positive_limit_pulses;
  // Where the axes start, in pulses from the mechanical origin.
  std::array<std::int64_t, 2> initial_positions_pulses{0, 0};
  // When true, simulated time stands still except through advance_time(): deterministic tests.
  bool manual_clock = false;
};

enum class ShotFault {
  kNone,
  kAnswerNg,  // NG instead of the reply (and the command is not carried out)
  kGarble,    // the reply's bytes scrambled (line noise, wrong baud rate)
  kTruncate,  // only the first half of the reply, then CR LF
  kSilent,    // no reply at all
};

class ShotSimulator {
 public:
  // Opens the pty and starts serving. Throws loupe::Error when no pty can be had.
  explicit ShotSimulator(ShotSimulatorOptions options = {});
  ~ShotSimulator();  // stops the server thread and closes the pty
  ShotSimulator(const ShotSimulator&) = delete;
  ShotSimulator& operator=(const ShotSimulator&) = delete;

  // The slave side of the pty, for clients.
  const std::string& device_path() const;

  // `fault` for the next command only, or for every command until clear_faults(); with a
  // `command_prefix` (e.g. "G:"), only commands starting with it are hit.
  void inject_fault(ShotFault fault, bool always = false, const std::string& command_prefix = "");
  void clear_faults();

  // Moves simulated time on (manual_clock only; with the wall clock it is a programmer error).
  void advance_time(std::chrono::milliseconds dt);

  // Truth, for tests.
  std::array<std::int64_t, 2> positions_pulses() const;  // logical positions, as Q: reports them
  bool busy() const;
  shot::Speed speed(int axis) const;
  std::vector<std::string> received_commands() const;  // every line received, in order

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace loupe::hw
