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
// one answered NG is not. disconnect() closes the line, as a pulled cable or a controller switched
// off mid-move does.
//
// Channel drives: a channel may front another model's mechanics instead of the simulator's own
// constant-speed one (ShotChannelDrive): the simulated world's stepper drives, so that a whole
// simulated bench runs over the real serial driver (hardware in the loop, hw/serial_stages.h).
#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hw/shot_protocol.h"

namespace loupe::hw {

// The mechanics behind one channel, in pulses from the mechanical origin. Called on the simulator's
// server thread (and from its truth accessors): implementations guard what they share.
class ShotChannelDrive {
 public:
  virtual ~ShotChannelDrive() = default;
  virtual void move_to(std::int64_t pulses) = 0;
  virtual void stop() = 0;            // L:1, L:2, L:W
  virtual void emergency_stop() = 0;  // L:E
  virtual std::int64_t position() const = 0;
  virtual bool moving() const = 0;
  virtual bool at_limit() const = 0;  // a hard limit switch is active
};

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
  // Per channel: the drive that moves it (null: the simulator's own motion at the F speed; the
  // hard limits and initial position above apply to those only).
  std::array<std::shared_ptr<ShotChannelDrive>, 2> drives;
};

enum class ShotFault {
  kNone,
  kAnswerNg,  // NG instead of the reply (and the command is not carried out)
  kGarble,    // the reply's bytes scrambled (line noise, wrong baud rate)
  kTruncate,  // only the first half of the reply, then CR LF
  kSilent,    // no reply at all
  kHangUp,    // the command is carried out, then the line is cut for good before the reply (see
              // disconnect()): with the prefix "G:", a cable pulled just as a move starts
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
  // Closes the line for good: the client's next read or write fails (the port hung up), and the
  // axes stop where they are, as a controller switched off does.
  void disconnect();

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
