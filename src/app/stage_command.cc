// `loupe stage`: talk to a stage controller directly (bench bring-up, diagnosis):
//   loupe stage --backend shot --port /dev/ttyUSB0 status
//   loupe stage --backend shot --port /dev/ttyUSB0 --axis 1 move --pulses 1000
// Positions are raw controller pulses here: this is below the motion layer and its soft limits.
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "core/error.h"
#include "hw/shot_controller.h"

namespace loupe::app {
namespace {

struct StageArgs {
  std::string backend = "shot";
  std::string port;
  int baud = 9600;
  int timeout_ms = 1000;
  bool no_rtscts = false;
  int axis = 0;  // 0: not given
  std::optional<std::int64_t> pulses, to_pulses;
};

std::unique_ptr<hw::ShotController> open_controller(const StageArgs& a) {
  hw::ShotControllerOptions options;
  options.serial.baud = a.baud;
  options.serial.rtscts = !a.no_rtscts;
  options.reply_timeout = std::chrono::milliseconds(a.timeout_ms);
  return std::make_unique<hw::ShotController>(a.port, options);
}

// The axes a command acts on: the one given with --axis, else both.
hw::shot::Channel channel_of(const StageArgs& a) {
  return a.axis == 0 ? hw::shot::Channel::kBoth : hw::shot::channel_of_axis(a.axis);
}

std::string axes_text(const StageArgs& a) { return a.axis == 0 ? "axes 1 and 2" : "axis " + std::to_string(a.axis); }

void print_status(const StageArgs& a) {
  const hw::shot::Status s = open_controller(a)->status();
  nlohmann::json j;
  j["port"] = a.port;
  j["positions_pulses"] = {s.positions_pulses[0], s.positions_pulses[1]};
  j["busy"] = s.busy;
  j["limits"] = {s.at_limit(1), s.at_limit(2)};  // a limit switch is active on axis 1, axis 2
  j["command_error"] = !s.ack1_ok;               // ACK1: the controller refused the last command
  std::cout << j.dump() << '\n';
}

void move(const StageArgs& a) {
  if (a.axis == 0) throw CLI::ValidationError("stage move", "give the axis to move with --axis 1 or --axis 2");
  auto controller = open_controller(a);
  if (a.pulses) {
    controller->move_relative(a.axis, *a.pulses);
    std::cout << "axis " << a.axis << ": moving by " << *a.pulses << " pulses\n";
  } else {
    controller->move_absolute(a.axis, *a.to_pulses);
    std::cout << "axis " << a.axis << ": moving to " << *a.to_pulses << " pulses\n";
  }
}

}  // namespace

void add_stage_command(CLI::App& app) {
  auto args = std::make_shared<StageArgs>();
  CLI::App* cmd = app.add_subcommand("stage", "Query or move a stage controller directly (raw pulses)");
  cmd->require_subcommand(1);
  cmd->add_option("--backend", args->backend, "Controller type: shot (SIGMA KOKI SHOT-302GS, SHOT-702, GSC-02)")
      ->check(CLI::IsMember({"shot"}));
  cmd->add_option("--port", args->port, "Serial device, e.g. /dev/ttyUSB0")->required();
  cmd->add_option("--baud", args->baud, "Baud rate (the controller's setting)")->capture_default_str();
  cmd->add_option("--timeout-ms", args->timeout_ms, "How long to wait for each reply")
      ->check(CLI::Range(1, 60000))
      ->capture_default_str();
  cmd->add_flag("--no-rtscts", args->no_rtscts, "Turn off RTS/CTS hardware flow control");
  cmd->add_option("--axis", args->axis, "Controller axis (1 or 2); home and stop act on both without it")
      ->check(CLI::Range(1, 2));

  cmd->add_subcommand("status", "Print positions, busy and limit switches as JSON")->callback([args] {
    print_status(*args);
  });

  CLI::App* move_cmd = cmd->add_subcommand("move", "Start a move of one axis (needs --axis)");
  auto* by = move_cmd->add_option("--pulses", args->pulses, "Relative move by this many pulses (M: then G:)");
  auto* to = move_cmd->add_option("--to-pulses", args->to_pulses, "Absolute move to this position (A: then G:)");
  by->excludes(to);
  move_cmd->require_option(1);
  move_cmd->callback([args] { move(*args); });

  cmd->add_subcommand("home", "Return to the mechanical origin (H:)")->callback([args] {
    open_controller(*args)->home(channel_of(*args));
    std::cout << axes_text(*args) << ": homing\n";
  });
  cmd->add_subcommand("stop", "Decelerating stop (L:)")->callback([args] {
    open_controller(*args)->stop(channel_of(*args));
    std::cout << axes_text(*args) << ": stopped\n";
  });
}

}  // namespace loupe::app
