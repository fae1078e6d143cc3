#pragma once
// One randomised trial of paper 002's peg-in-hole on the simulated bench, shared by `loupe run`
// and `loupe trials`: a seed gives a bench (the base bench file with that seed: parts, cameras and
// axes as made, other sensor noise), CCD-3's zoom lens set to the resolution asked for (3 to 5
// um/px: the nominal 4 um/px at 60 mm scaled by the zoom), and a feeding position of the carrier
// away from the approach position (the peg is gripped there, then carried to the approach: the
// procedure's phase 2). The trial plays the bench's operator for the intrinsics: it shows CCD-3 a
// 10 x 17 mm chessboard (paper 002 §VI.A(1)) in a dozen poses and hands the procedure the inner
// corners as a board detector reports them (the true camera's projection plus Gaussian noise);
// the procedure runs Zhang's method on them. The outcome is measured against the world's truth.
#include <filesystem>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "assembly/peg002_procedure.h"
#include "assembly/trial_statistics.h"
#include "hw/bench_config.h"
#include "hw/simulated_bench.h"
#include "render/gl_context.h"

namespace loupe::assembly {

struct Peg002TrialOptions {
  double um_per_px = 3.0;  // CCD-3's resolution at the working distance (paper: 3 to 5)
  // The feeding position: the carrier's offset from the approach position (mm, world X, Y, Z),
  // plus N(0, sigma) per axis.
  Eigen::Vector3d feed_offset_mm{0.0, -1.0, 0.0};
  double feed_sigma_mm = 0.1;
  // The chessboard the operator shows CCD-3 for Zhang's method (assets/models/chessboard.glb):
  // held at the wizard's suggested poses, rendered and detected (assembly/imaged_board_calibration.h).
  // Required by calibration() (and so by run()).
  std::filesystem::path calibration_target_model;
  Peg002Options procedure;
  // Set: the bench as made (cameras, stages) comes from this seed and the trial's seed makes only
  // its parts (truth.part_seed), feeding position and noise (loupe trials --same-bench). Unset:
  // the trial's seed makes the whole bench.
  std::optional<std::uint64_t> bench_seed;
  int max_procedure_steps = 60;  // step() calls before the trial is called stuck
  // The zoom that gives um_per_px (CCD-3 images 4 um/px at its 60 mm working distance at zoom 1).
  double zoom() const { return 4.0 / um_per_px; }
  void check() const;  // throws loupe::Error naming the bad option
};

// The bench of trial `seed`: `base` with its seed (or options.bench_seed, and `seed` as its part
// seed) and each camera's noise seed replaced.
hw::BenchConfig peg002_trial_bench(const hw::BenchConfig& base, std::uint64_t seed,
                                   const Peg002TrialOptions& options = {});

struct Peg002Outcome {
  std::uint64_t seed = 0;
  double um_per_px = 0.0;
  bool success = false;
  std::string reason;  // why it failed; empty on success
  std::string stage;   // the stage it ended in
  std::optional<Peg002TruthError> initial;    // true, before anything moved
  std::optional<Peg002TruthError> at_insertion;  // true, after alignment (or where it stopped)
  std::optional<Peg002TruthError> after;      // true, at the end
  std::optional<double> registration_error_px, predicted_lateral_um, e_av_px, calibration_residual_px,
      intrinsics_rms_px;
  // CCD-3's Zhang intrinsics against the true camera: fx (%), the principal point (px), and the
  // solve's options after the wizard's advice ("fix_principal_point ...").
  std::optional<double> intrinsics_fx_error_pct, intrinsics_principal_point_error_px;
  // side_camera_z: CCD-2's last Z (hole minus tip) against the truth (um).
  std::optional<double> side_z_error_um;
  std::string intrinsics_flags;
  Peg002Counts counts;
  int procedure_steps = 0;
  double bench_time_s = 0.0;
  nlohmann::json to_json() const;
};

// The record trial_statistics.h summarises: registration_error_px, lateral_error_um (the peg's
// tip against the hole axis at insertion, true), predicted_lateral_um, align_x_steps,
// align_z_steps, procedure_steps; side_z_error_um where the side camera measured.
TrialRecord to_trial_record(const Peg002Outcome& outcome, int index = 0);

class Peg002Trial {
 public:
  // Builds the trial's bench (rendering through `context`, or a context of its own), sets the
  // zoom and moves the carrier to the feeding position. `session` may be null; it must outlive
  // the trial.
  Peg002Trial(const hw::BenchConfig& base, std::uint64_t seed, const Peg002TrialOptions& options = {},
              GlContext* context = nullptr, Session* session = nullptr);

  // Runs the procedure to its end. Never throws for a failure of the trial itself: that is the
  // outcome's reason.
  Peg002Outcome run();
  // What the trial hands the procedure: the board views the operator's wizard kept (the target
  // held at each suggested pose in front of CCD-3, imaged and detected) and the solve options its
  // advice ended at. Made on the first call (about a dozen CCD-3 frames), then kept. Throws
  // loupe::Error when the views cannot give a calibration the wizard would save.
  const Peg002Calibration& calibration();

  hw::SimulatedBench& bench() { return *bench_; }
  const hw::BenchConfig& config() const { return config_; }
  // The options the trial runs with: those given, with CCD-3's pose prior taken from the mounting
  // tolerance the bench file declares.
  const Peg002TrialOptions& options() const { return options_; }
  const Peg002Procedure* procedure() const { return procedure_.get(); }

 private:
  hw::BenchConfig config_;
  std::uint64_t seed_;
  Peg002TrialOptions options_;
  Session* session_;
  std::unique_ptr<hw::SimulatedBench> bench_;
  std::unique_ptr<Peg002Procedure> procedure_;
  std::optional<Peg002TruthError> initial_;
  std::optional<Peg002Calibration> calibration_;
};

}  // namespace loupe::assembly
