#pragma once
// One randomised trial of paper 000's alignment on the simulated bench (issue 6 §5), shared by
// `loupe run` and `loupe trials`: a seed gives a bench (the base bench file with that seed: other
// cameras, axes and parts as made, other sensor noise) whose parts start somewhere else within the
// range an operator's manual pre-adjustment leaves (paper 000 §IV.B: "the initial poses of the two
// components are manually adjusted"): on top of the scene's nominal start (B 0.6 deg about Y,
// 1.5 deg about Z, 60 um off in X), each part's true pose departs by N(0, sigma) per axis,
// sigma = 0.05 deg and 15 um by default. A part turns about its model origin, which for A is its
// bottom face 30 mm below the top that the cameras see: 0.05 deg moves A's top by 26 um per sigma
// (0.15 deg would move it 80 um, beyond the feature search windows).
// The trial calibrates the Jacobians on that bench (assembly/jacobian_calibration_run.h), runs
// the procedure, and measures the outcome against the world's truth.
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "assembly/align000_procedure.h"
#include "assembly/expected_image.h"
#include "assembly/jacobian_calibration_run.h"
#include "assembly/trial_statistics.h"
#include "hw/bench_config.h"
#include "hw/simulated_bench.h"
#include "render/gl_context.h"

namespace loupe::assembly {

struct Align000TrialOptions {
  double initial_rotation_sigma_deg = 0.05;  // per axis, each part (about its model origin)
  double initial_position_sigma_mm = 0.015;  // per axis, each part
  Align000Options procedure = Align000Options::fast();
  JacobianCalibrationOptions jacobians = default_jacobians();
  // Set: the bench as made (cameras, stages) comes from this seed and the trial's seed makes only
  // its parts (truth.part_seed) and noise, so one calibration serves every trial (loupe trials).
  // Unset: the trial's seed makes the whole bench.
  std::optional<std::uint64_t> bench_seed;
  int max_procedure_steps = 200;       // step() calls before the trial is called stuck
  int max_calibration_steps = 20000;
  // The Jacobian run without its §V.B validation moves and with 2 moves per direction (trials
  // only need the Jacobians, and each trial's bench is calibrated anew).
  static JacobianCalibrationOptions default_jacobians();
  void check() const;  // throws loupe::Error naming the bad option
};

// The bench of trial `seed`: `base` with its seed (or options.bench_seed, and `seed` as its part
// seed), the truth's part deviations and each camera's noise seed replaced.
hw::BenchConfig align000_trial_bench(const hw::BenchConfig& base, std::uint64_t seed, const Align000TrialOptions& options);

struct Align000Outcome {
  std::uint64_t seed = 0;
  bool success = false;
  std::string reason;            // why it failed; empty on success
  std::string stage;             // the stage it ended in
  std::optional<AlignmentError> initial_error;  // true, before anything moved
  std::optional<AlignmentError> final_error;    // true, at the end of position alignment (or when it stopped)
  std::optional<AlignmentError> after_insertion;
  Align000Counts counts;
  int procedure_steps = 0;
  int calibration_steps = 0;
  double bench_time_s = 0.0;
  nlohmann::json to_json() const;
};

// The record trial_statistics.h summarises: orientation_error_deg, position_error_um (the paper's
// per-axis maxima, true), lateral_distance_um, dtheta_{x,y,z}_deg, dx_um, dy_um, steps (control
// steps of coarse + fine + position), coarse_steps, fine_steps, position_steps, insertion_steps,
// procedure_steps.
TrialRecord to_trial_record(const Align000Outcome& outcome, int index = 0);

class Align000Trial {
 public:
  // Builds the trial's bench (rendering through `context`, or a context of its own). `session`
  // may be null; it must outlive the trial.
  Align000Trial(const hw::BenchConfig& base, std::uint64_t seed, const Align000TrialOptions& options = {},
                GlContext* context = nullptr, Session* session = nullptr);

  // Calibrates the Jacobians, then runs the procedure to its end. Never throws for a failure of
  // the trial itself: that is the outcome's reason.
  Align000Outcome run();
  // The same in two halves, for callers that save the calibration first (loupe run).
  bool calibrate(Align000Outcome& outcome);
  void align(const Align000Calibration& calibration, Align000Outcome& outcome);

  hw::SimulatedBench& bench() { return *bench_; }
  // The images the bench's cameras would take of a believed scene (on the bench's context), for
  // Align000Procedure::set_expected_image; valid while the trial lives.
  ExpectedImage expected_image() { return imager_->function(); }
  const hw::BenchConfig& config() const { return config_; }
  const JacobianCalibrationResult* calibration() const;
  const Align000Procedure* procedure() const { return procedure_.get(); }

 private:
  hw::BenchConfig config_;
  std::uint64_t seed_;
  Align000TrialOptions options_;
  Session* session_;
  std::unique_ptr<GlContext> own_context_;  // when none was given: the bench's and the imager's
  std::unique_ptr<hw::SimulatedBench> bench_;
  std::unique_ptr<ExpectedImager> imager_;
  std::unique_ptr<JacobianCalibrationRun> calibration_run_;
  std::unique_ptr<Align000Procedure> procedure_;
};

}  // namespace loupe::assembly
