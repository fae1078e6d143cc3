#include "hw/bench.h"

#include "core/error.h"
#include "hw/bench_config.h"
#include "hw/hardware_bench.h"
#include "hw/simulated_bench.h"

namespace loupe::hw {
namespace {

constexpr std::pair<StageRole, const char*> kRoles[] = {
    {StageRole::kManipulator, "manipulator"}, {StageRole::kRotationPlatform, "rotation_platform"},
    {StageRole::kFocusDrive, "focus_drive"},  {StageRole::kObjectStage, "object_stage"},
    {StageRole::kCarrier, "carrier"},         {StageRole::kGripper, "gripper"},
    {StageRole::kOther, "other"}};

}  // namespace

StageRole stage_role_from_string(const std::string& name) {
  std::string list;
  for (const auto& [role, text] : kRoles) {
    if (name == text) return role;
    list += (list.empty() ? "" : ", ") + std::string(text);
  }
  throw Error("unknown stage role '" + name + "' (roles: " + list + ")");
}

const char* to_string(StageRole role) {
  for (const auto& [r, text] : kRoles) {
    if (r == role) return text;
  }
  return "?";
}

void Bench::no_such_camera(const std::string& name) const {
  std::string list;
  for (const auto& n : camera_names()) list += (list.empty() ? "" : ", ") + n;
  throw Error("bench '" + this->name() + "' has no camera '" + name + "' (cameras: " + list + ")");
}

const StageGroup& Bench::stage(StageRole role) const {
  for (const StageGroup& g : stages()) {
    if (g.role == role) return g;
  }
  throw Error("bench '" + name() + "' has no " + to_string(role) + " stage");
}

std::unique_ptr<Bench> open_bench(const BenchConfig& config, bool simulate) {
  if (config.hardware && !simulate) return std::make_unique<HardwareBench>(config);
  return std::make_unique<SimulatedBench>(config);
}

}  // namespace loupe::hw
