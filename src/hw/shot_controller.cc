#include "hw/shot_controller.h"

#include <thread>

#include "core/error.h"
#include "core/log.h"

namespace loupe::hw {

ShotController::ShotController(const std::string& port_path, const ShotControllerOptions& options)
    : ShotController(SerialPort::open(port_path, options.serial), options.reply_timeout) {}

ShotController::ShotController(SerialPort port, std::chrono::milliseconds reply_timeout)
    : port_(std::move(port)), reply_timeout_(reply_timeout) {
  LOUPE_CHECK(reply_timeout_.count() > 0, "the reply timeout must be positive");
}

void ShotController::fail(const std::string& command, const std::string& context, const std::string& what) const {
  throw Error("SHOT controller on " + port_.path() + ": `" + command + "`" + (context.empty() ? "" : " (" + context + ")") +
              " " + what);
}

std::string ShotController::exchange(const std::string& command, const std::string& context) {
  port_.discard_input();
  try {
    port_.write_line(command, reply_timeout_);
  } catch (const Error& e) {
    fail(command, context, std::string("could not be sent: ") + e.what());
  }
  std::optional<std::string> reply;
  try {
    reply = port_.read_line(reply_timeout_);
  } catch (const Error& e) {
    fail(command, context, std::string("got no usable reply: ") + e.what());
  }
  if (!reply) {
    const std::string partial = port_.partial_line();
    fail(command, context,
         "got no reply within " + std::to_string(reply_timeout_.count()) + " ms" +
             (partial.empty() ? "" : " (only `" + shot::escaped(partial) + "` without a line end)"));
  }
  LOUPE_LOG(kDebug, "SHOT " << port_.path() << ": " << command << " -> " << shot::escaped(*reply));
  return *reply;
}

void ShotController::expect_ok(const std::string& command, const std::string& context) {
  const std::string reply = exchange(command, context);
  shot::Ack ack{};
  try {
    ack = shot::parse_ack(reply);
  } catch (const Error&) {
    fail(command, context, "answered `" + shot::escaped(reply) + "` instead of OK");
  }
  if (ack == shot::Ack::kNg) fail(command, context, "answered NG");
}

void ShotController::move_then_go(const std::string& move) {
  std::lock_guard lock(mutex_);
  expect_ok(move);
  expect_ok(shot::go_command(), "after `" + move + "`");
}

void ShotController::home(shot::Channel channel) {
  std::lock_guard lock(mutex_);
  expect_ok(shot::home_command(channel));
}

void ShotController::move_relative(int axis, std::int64_t pulses) {
  move_then_go(shot::move_command(shot::MoveKind::kRelative, axis, pulses));
}

void ShotController::move_absolute(int axis, std::int64_t pulses) {
  move_then_go(shot::move_command(shot::MoveKind::kAbsolute, axis, pulses));
}

void ShotController::move_relative_both(std::int64_t pulses1, std::int64_t pulses2) {
  move_then_go(shot::move_both_command(shot::MoveKind::kRelative, pulses1, pulses2));
}

void ShotController::move_absolute_both(std::int64_t pulses1, std::int64_t pulses2) {
  move_then_go(shot::move_both_command(shot::MoveKind::kAbsolute, pulses1, pulses2));
}

void ShotController::jog(int axis, shot::Direction direction) { move_then_go(shot::jog_command(axis, direction)); }

void ShotController::stop(shot::Channel channel) {
  std::lock_guard lock(mutex_);
  expect_ok(shot::stop_command(channel));
}

void ShotController::emergency_stop() {
  std::lock_guard lock(mutex_);
  expect_ok(shot::emergency_stop_command());
}

void ShotController::set_logical_origin(shot::Channel channel) {
  std::lock_guard lock(mutex_);
  expect_ok(shot::logical_origin_command(channel));
}

void ShotController::set_speed(int axis, const shot::Speed& speed) {
  const std::string command = shot::speed_command(axis, speed);
  std::lock_guard lock(mutex_);
  expect_ok(command);
}

// Q:, !: and ?: answer data, or NG when the controller refuses.
template <typename Parse>
auto ShotController::query(const std::string& command, Parse parse) {
  std::lock_guard lock(mutex_);
  const std::string reply = exchange(command, "");
  if (reply == "NG") fail(command, "", "answered NG");
  try {
    return parse(reply);
  } catch (const Error& e) {
    fail(command, "", std::string("got a ") + e.what());
  }
}

shot::Status ShotController::status() { return query(shot::status_command(), shot::parse_status); }
bool ShotController::busy() { return query(shot::ready_command(), shot::parse_busy); }
std::string ShotController::version() { return query(shot::version_command(), shot::parse_identification); }
std::string ShotController::name() { return query(shot::name_command(), shot::parse_identification); }

void ShotController::wait_until_ready(std::chrono::milliseconds timeout, std::chrono::milliseconds poll_interval) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (busy()) {
    if (std::chrono::steady_clock::now() >= deadline) {
      throw Error("SHOT controller on " + port_.path() + ": still busy after " + std::to_string(timeout.count()) +
                  " ms");
    }
    std::this_thread::sleep_for(poll_interval);
  }
}

}  // namespace loupe::hw
