// Motion safety as properties (issue 16): random command sequences, hostile values included, sent
// through the motion layer to devices that record what reaches them. Whatever the sequence:
// - no move reaches a device outside its axis's soft limits, or farther than max_step from the
//   axis's last target, and no speed above max_speed;
// - after an emergency stop, a reported fault or a polled device fault, every move and speed
//   command is refused (MotionRefused) and none reaches a device until reset() succeeds, which it
//   does only once no device reports a fault;
// - every refusal is a loupe::Error, never anything else.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "core/log.h"
#include "hw/motion_layer.h"

namespace loupe::hw {
namespace {

// A device that moves at once and records every command that reaches it.
class RecordingAxis final : public Axis {
 public:
  RecordingAxis(std::string name, AxisKind kind) : name_(std::move(name)), kind_(kind) {}
  std::string name() const override { return name_; }
  AxisKind kind() const override { return kind_; }
  void move_to(double position) override {
    if (refuse_next_) {
      refuse_next_ = false;
      throw Error("axis '" + name_ + "': NG");
    }
    moves.push_back({status_.target, position});
    status_.target = status_.position = position;
  }
  void stop() override {}
  void emergency_stop() override { ++emergency_stops; }
  AxisStatus status() const override { return status_; }
  void set_speed(double speed) override { speeds.push_back(speed); }

  void set_device_fault(bool fault) {
    status_.fault = fault;
    status_.fault_reason = fault ? "driver overheated" : "";
  }
  void refuse_next_move() { refuse_next_ = true; }

  struct Move {
    double from, to;
  };
  std::vector<Move> moves;
  std::vector<double> speeds;
  int emergency_stops = 0;

 private:
  std::string name_;
  AxisKind kind_;
  AxisStatus status_;
  bool refuse_next_ = false;
};

struct Bench {
  std::vector<std::shared_ptr<RecordingAxis>> axes;
  std::vector<AxisLimits> limits;
  MotionLayer layer;
};

Bench make_bench() {
  Bench b;
  const struct {
    const char* name;
    AxisKind kind;
    AxisLimits limits;
  } specs[] = {
      {"x", AxisKind::kTranslation, {-2.0, 3.0, 0.25, 1.0}},
      {"z", AxisKind::kTranslation, {0.0, 0.5, 0.01, 0.2}},
      {"rz", AxisKind::kRotation, {-0.1, 0.1, 0.002, 0.05}},
  };
  for (const auto& s : specs) {
    b.axes.push_back(std::make_shared<RecordingAxis>(s.name, s.kind));
    b.limits.push_back(s.limits);
    b.layer.add_axis(b.axes.back(), s.limits);
  }
  return b;
}

// A value drawn to hit every branch: near the current target, at and across the limits, huge,
// and not a number at all.
double hostile_value(std::mt19937& rng, double centre, const AxisLimits& limits) {
  const double span = limits.soft_max - limits.soft_min;
  switch (std::uniform_int_distribution<int>(0, 9)(rng)) {
    case 0: return limits.soft_min;
    case 1: return limits.soft_max;
    case 2: return std::nextafter(limits.soft_max, 1e300);
    case 3: return std::numeric_limits<double>::quiet_NaN();
    case 4: return std::uniform_int_distribution<int>(0, 1)(rng) ? 1e308 : -std::numeric_limits<double>::infinity();
    case 5: return centre + std::uniform_real_distribution<double>(-span, span)(rng);
    default: return centre + std::uniform_real_distribution<double>(-2, 2)(rng) * limits.max_step;
  }
}

struct SequenceCounts {
  int moves_reached = 0;       // moves that reached a device
  int refused_latched = 0;     // moves and speeds refused because a fault was latched
  int refused_otherwise = 0;   // refused for a limit, a step, a value or by the device
};

SequenceCounts run_random_sequence(unsigned seed, int commands) {
  SequenceCounts counts;
  SCOPED_TRACE("seed " + std::to_string(seed));
  std::mt19937 rng(seed);
  Bench b = make_bench();
  const std::size_t n = b.axes.size();
  bool latched = false;
  for (int c = 0; c < commands; ++c) {
    const std::size_t i = std::uniform_int_distribution<std::size_t>(0, n - 1)(rng);
    RecordingAxis& axis = *b.axes[i];
    const AxisLimits& limits = b.limits[i];
    const std::size_t moves_before = axis.moves.size(), speeds_before = axis.speeds.size();
    // Of 30: 10 absolute moves, 8 relative, 4 speeds (these 22 must be refused while latched),
    // then an emergency stop, a reported fault, a poll, a device refusal and 4 resets.
    const int op = std::uniform_int_distribution<int>(0, 29)(rng);
    const bool moves_or_speed = op < 22;
    bool refused = false;
    try {
      if (op < 10) {
        b.layer.move_to(axis.name(), hostile_value(rng, axis.status().target, limits));
      } else if (op < 18) {
        b.layer.move_by(axis.name(), hostile_value(rng, 0.0, limits));
      } else if (op < 22) {
        const double speed = std::uniform_int_distribution<int>(0, 3)(rng) == 0
                                 ? -limits.max_speed
                                 : std::uniform_real_distribution<double>(0, 1.5)(rng) * limits.max_speed;
        b.layer.set_speed(axis.name(), speed);
      } else if (op == 22) {
        b.layer.emergency_stop("operator");
        latched = true;
        for (const auto& a : b.axes) EXPECT_GE(a->emergency_stops, 1);
      } else if (op == 23) {
        b.layer.report_fault("contact");
        latched = true;
      } else if (op == 24) {
        axis.set_device_fault(std::uniform_int_distribution<int>(0, 1)(rng) == 1);
        b.layer.poll();
        if (axis.status().fault) latched = true;
      } else if (op == 25) {
        axis.refuse_next_move();
      } else {
        bool any_device_fault = false;
        for (const auto& a : b.axes) any_device_fault |= a->status().fault;
        if (std::uniform_int_distribution<int>(0, 1)(rng) && any_device_fault) {
          for (const auto& a : b.axes) a->set_device_fault(false);
          any_device_fault = false;
        }
        try {
          b.layer.reset();
          EXPECT_FALSE(any_device_fault) << "reset succeeded while a device reports a fault";
          latched = false;
        } catch (const MotionRefused&) {
          EXPECT_TRUE(any_device_fault) << "reset refused with no device fault";
        }
      }
    } catch (const MotionRefused&) {
      refused = true;
    } catch (const Error&) {
      refused = true;  // the device's own refusal (NG)
    }
    EXPECT_EQ(latched, b.layer.fault().has_value()) << "command " << c;
    if (latched && moves_or_speed) {
      EXPECT_TRUE(refused) << "command " << c << " (op " << op << ") passed a latched fault";
      EXPECT_EQ(axis.moves.size(), moves_before) << "a move reached the device after a fault";
      EXPECT_EQ(axis.speeds.size(), speeds_before) << "a speed reached the device after a fault";
    }
    if (refused && moves_or_speed) ++(latched ? counts.refused_latched : counts.refused_otherwise);
    counts.moves_reached += static_cast<int>(axis.moves.size() - moves_before);
    for (std::size_t m = moves_before; m < axis.moves.size(); ++m) {
      const auto& move = axis.moves[m];
      EXPECT_TRUE(std::isfinite(move.to));
      EXPECT_GE(move.to, limits.soft_min) << "command " << c;
      EXPECT_LE(move.to, limits.soft_max) << "command " << c;
      EXPECT_LE(std::abs(move.to - move.from), limits.max_step) << "command " << c;
    }
    for (std::size_t s = speeds_before; s < axis.speeds.size(); ++s) {
      EXPECT_GT(axis.speeds[s], 0.0);
      EXPECT_LE(axis.speeds[s], limits.max_speed);
    }
    if (::testing::Test::HasFailure()) break;  // one broken property is enough to read
  }
  return counts;
}

TEST(MotionSafetyProperty, RandomCommandSequencesKeepTheLimitsAndTheLatchedFault) {
  // Thousands of latched faults: their warnings would bury the test's own output.
  const LogLevel level = log_level();
  set_log_level(LogLevel::kError);
  SequenceCounts total;
  for (unsigned seed = 1; seed <= 200; ++seed) {
    const SequenceCounts counts = run_random_sequence(seed, 400);
    if (HasFailure()) break;
    total.moves_reached += counts.moves_reached;
    total.refused_latched += counts.refused_latched;
    total.refused_otherwise += counts.refused_otherwise;
  }
  set_log_level(level);
  if (HasFailure()) return;
  // The sequences must reach every branch often: moves passed, refused for a latched fault, refused
  // for a limit. (80 000 commands.)
  EXPECT_GT(total.moves_reached, 2000);
  EXPECT_GT(total.refused_latched, 2000);
  EXPECT_GT(total.refused_otherwise, 2000);
  std::printf("moves reached the devices: %d, refused while latched: %d, refused otherwise: %d\n",
              total.moves_reached, total.refused_latched, total.refused_otherwise);
}

}  // namespace
}  // namespace loupe::hw
