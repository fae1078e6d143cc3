// `loupe bench`: a bench from its file (the simulated one unless the file names hardware):
// snapshots of its cameras (with the truth beside them on the simulated bench), stage moves
// through the motion layer, and the stages' status. The simulated bench starts every run from its
// configured initial state: it keeps no state between runs.
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/json_reader.h"
#include "core/units.h"
#include "hw/simulated_bench.h"

namespace loupe::app {
namespace {

struct BenchArgs {
  std::string config;
  std::string camera, out, truth_out;
  std::string axis, by;
  bool simulate = false;
  double zoom = 1.0;
};

// Positions in the units the keys name: mm for translations, degrees for rotations.
nlohmann::json status_json(const hw::MotionLayer& motion) {
  nlohmann::json j;
  for (const auto& name : motion.axis_names()) {
    const hw::AxisStatus s = motion.status(name);
    const bool rotation = motion.kind(name) == hw::AxisKind::kRotation;
    const auto show = [rotation](double v) { return rotation ? rad_to_deg(v) : v; };
    const std::string unit = rotation ? "_deg" : "_mm";
    j["axes"][name] = {{"position" + unit, show(s.position)}, {"target" + unit, show(s.target)},
                       {"moving", s.moving}, {"at_limit", s.at_limit}};
  }
  j["fault"] = motion.fault() ? nlohmann::json(*motion.fault()) : nlohmann::json(nullptr);
  return j;
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto a = std::make_shared<BenchArgs>();
  CLI::App* cmd = app.add_subcommand("bench", "The simulated bench: snapshots, stage moves, status");
  cmd->add_option("--config", a->config, "Bench file (assets/benches/paper000.json or paper002.json)")->required();
  cmd->add_flag("--simulate", a->simulate, "Use the simulated bench even where the file names hardware");
  cmd->require_subcommand(1);

  CLI::App* snap = cmd->add_subcommand("snapshot", "Grab one frame of a camera, with the truth beside it");
  snap->add_option("--camera", a->camera, "Camera name")->required();
  snap->add_option("--out", a->out, "Image file (8-bit PNG)")->required();
  snap->add_option("--truth-out", a->truth_out, "The truth of the frame (JSON)");
  snap->add_option("--zoom", a->zoom, "Zoom relative to the scene's intrinsics (simulated bench; see zoom_range)");
  snap->callback([a] {
    const auto bench = hw::open_bench(hw::load_bench_config(a->config), a->simulate);
    auto* sim = dynamic_cast<hw::SimulatedBench*>(bench.get());
    if (!a->truth_out.empty() && sim == nullptr) {
      throw Error("--truth-out: only the simulated bench knows the truth");
    }
    if (a->zoom != 1.0) {
      if (sim == nullptr) throw Error("--zoom: the hardware bench has no zoom drive");
      sim->set_zoom(a->camera, a->zoom);
    }
    const hw::Frame frame = bench->camera(a->camera).grab();
    write_image_atomically(a->out, frame.image);
    std::cout << a->out << '\n';
    if (!a->truth_out.empty()) {
      write_file_atomically(a->truth_out, sim->frame_truth(a->camera, frame).dump(1) + "\n");
      std::cout << a->truth_out << '\n';
    }
  });

  CLI::App* move = cmd->add_subcommand("move", "Move an axis through the motion layer and let it settle");
  move->add_option("--axis", a->axis, "Axis name")->required();
  move->add_option("--by", a->by, "Relative move with its unit: 150um, 0.2mm, 0.5deg, 0.01rad")->required();
  move->callback([a] {
    const auto bench = hw::open_bench(hw::load_bench_config(a->config), a->simulate);
    hw::MotionLayer& motion = bench->motion();
    motion.move_by(a->axis, hw::parse_motion_value(a->by, motion.kind(a->axis)));
    const double t = bench->settle();
    nlohmann::json j = status_json(motion);
    j["settled_after_s"] = t;
    std::cout << j.dump(1) << '\n';
    if (motion.fault()) throw Error("the move ended in a fault: " + *motion.fault());
  });

  CLI::App* status = cmd->add_subcommand("status", "Print every axis's position and the fault state");
  status->callback([a] {
    const auto bench = hw::open_bench(hw::load_bench_config(a->config), a->simulate);
    nlohmann::json j = status_json(bench->motion());
    j["bench"] = bench->name();
    j["simulated"] = bench->simulated();
    for (const auto& g : bench->stages()) j["stages"][g.name] = {{"role", hw::to_string(g.role)}, {"axes", g.axes}};
    j["cameras"] = bench->camera_names();
    std::cout << j.dump(1) << '\n';
  });
}

}  // namespace loupe::app
