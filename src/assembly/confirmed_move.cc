#include "assembly/confirmed_move.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace loupe::assembly {

void confirmed_move(hw::Bench& bench, ProcedureLog& log, const std::vector<std::pair<std::string, double>>& targets,
                    const std::string& why, const MoveTiming& timing, const std::map<std::string, double>& max_speed,
                    const std::map<std::string, double>& resolution) {
  hw::MotionLayer& motion = bench.motion();
  double time_s = 0.0;
  for (const auto& [axis, target] : targets) {
    const hw::AxisStatus before = motion.status(axis);
    log.log(record_kind::kCommand, {{"command", "move_to"}, {"axis", axis}, {"from", before.target},
                                    {"to", target}, {"why", why}});
    try {
      motion.move_to(axis, target);
    } catch (const hw::MotionRefused& e) {
      throw Error("motion refused (" + why + "): " + e.what());
    }
    time_s = std::max(time_s, std::abs(target - before.position) / max_speed.at(axis));
  }
  const double timeout_s = time_s * timing.time_factor + timing.margin_s;
  const double took_s = bench.settle(timeout_s);
  motion.poll();
  if (const auto fault = motion.fault()) throw Error("motion fault (" + why + "): " + *fault);
  for (const auto& [axis, target] : targets) {
    const hw::AxisStatus s = motion.status(axis);
    const double tol = timing.tolerance_steps * resolution.at(axis);
    if (s.moving || std::abs(s.position - s.target) > tol) {
      throw Error("axis '" + axis + "' did not reach its target within " + std::to_string(timeout_s) +
                  " s of bench time (" + why + "): encoder at " + std::to_string(s.position) + ", target " +
                  std::to_string(s.target) + (s.moving ? ", still reporting motion: stalled?" : ""));
    }
  }
  log.log(record_kind::kNote, {{"note", "motion done"}, {"why", why}, {"settle_s", took_s}});
}

}  // namespace loupe::assembly
