#pragma once
// One guarded motion of a procedure: every axis commanded to its absolute target through the motion
// layer (each command logged), the bench settled for as long as the slowest axis needs (distance /
// speed) times a factor plus a margin, then a latched fault (contact, emergency stop) or an axis
// that did not get within a few steps of its target (a stalled stage) is an error naming why the
// move was made. Shared by the procedures (align000, peg002).
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "assembly/session.h"
#include "hw/bench.h"

namespace loupe::assembly {

struct MoveTiming {
  double time_factor = 1.5;      // of distance / max speed
  double margin_s = 0.5;         // added to it (bench time)
  double tolerance_steps = 1.5;  // encoder within this many resolution steps of the target
};

// max_speed, resolution: per axis (mm/s or rad/s; mm or rad), every axis of `targets` included.
// Throws loupe::Error for a refused motion, a fault, or an axis short of its target.
void confirmed_move(hw::Bench& bench, ProcedureLog& log, const std::vector<std::pair<std::string, double>>& targets,
                    const std::string& why, const MoveTiming& timing, const std::map<std::string, double>& max_speed,
                    const std::map<std::string, double>& resolution);

}  // namespace loupe::assembly
