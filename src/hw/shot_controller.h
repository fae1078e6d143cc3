#pragma once
// A SIGMA KOKI two-axis stage controller (SHOT-302GS, SHOT-702, GSC-02) in SHOT command mode on
// a serial line. Every call is one or two request/reply exchanges; motion commands return as soon
// as the controller has accepted them (poll busy() or status(), or wait_until_ready()).
//
// Errors: a reply of NG, a garbled or truncated reply, or none within the reply timeout throws
// loupe::Error naming the port and the command, e.g.
//   SHOT controller on /dev/ttyUSB0: `M:1+P1000` answered NG
// Before each command, input left over from an earlier exchange (a late reply) is discarded so
// that one lost reply never shifts every later reply by one.
//
// The calls are serialised by a mutex, so the axes of one controller may share it.
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

#include "hw/serial_port.h"
#include "hw/shot_protocol.h"

namespace loupe::hw {

struct ShotControllerOptions {
  SerialPortOptions serial;                          // 9600 baud, RTS/CTS by default
  std::chrono::milliseconds reply_timeout{1000};     // per reply
};

class ShotController {
 public:
  // Opens the port. Throws loupe::Error when it cannot be opened (nothing is sent yet: the
  // controller may still be switched off; name() or status() finds out).
  ShotController(const std::string& port_path, const ShotControllerOptions& options = {});
  ShotController(SerialPort port, std::chrono::milliseconds reply_timeout);

  const std::string& port_path() const { return port_.path(); }

  // Returns to the mechanical origin; the position reads 0 there.
  void home(shot::Channel channel);
  // M: (by `pulses`) or A: (to `pulses`), then G:. `axis` is 1 or 2.
  void move_relative(int axis, std::int64_t pulses);
  void move_absolute(int axis, std::int64_t pulses);
  void move_relative_both(std::int64_t pulses1, std::int64_t pulses2);
  void move_absolute_both(std::int64_t pulses1, std::int64_t pulses2);
  // J: then G:: moves until stop() or a limit switch.
  void jog(int axis, shot::Direction direction);
  void stop(shot::Channel channel);  // decelerating stop (L:1, L:2, L:W)
  void emergency_stop();             // immediate stop of both axes (L:E)
  // Makes the current position the logical origin (it reads 0 from now on).
  void set_logical_origin(shot::Channel channel);
  void set_speed(int axis, const shot::Speed& speed);

  shot::Status status();  // Q:
  bool busy();            // !:
  std::string version();  // ?:V
  std::string name();     // ?:N

  // Polls !: every `poll_interval` until the controller is ready; throws loupe::Error when it is
  // still busy after `timeout`.
  void wait_until_ready(std::chrono::milliseconds timeout,
                        std::chrono::milliseconds poll_interval = std::chrono::milliseconds(20));

 private:
  // Sends `command` and returns its reply line; throws when none arrives in time.
  std::string exchange(const std::string& command, const std::string& context);
  // Sends `command` and requires OK. `context` names what came before (e.g. "after `M:1+P1000`").
  void expect_ok(const std::string& command, const std::string& context = "");
  void move_then_go(const std::string& move);
  template <typename Parse>
  auto query(const std::string& command, Parse parse);
  [[noreturn]] void fail(const std::string& command, const std::string& context, const std::string& what) const;

  std::mutex mutex_;
  SerialPort port_;
  std::chrono::milliseconds reply_timeout_;
};

}  // namespace loupe::hw
