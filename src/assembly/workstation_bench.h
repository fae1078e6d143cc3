#pragma once
// The bench a workstation drives, with the procedures it offers and what the AR overlay draws:
// paper 002's or paper 000's simulated bench (a bench as made from a seed, as `loupe run` builds
// it), or a hardware bench from a bench file's "hardware" section. Built on the workstation's
// worker thread, whose OpenGL context the simulated cameras render with.
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "assembly/procedure.h"
#include "assembly/session.h"
#include "calib/calibration_set.h"
#include "core/camera.h"
#include "hw/bench.h"
#include "hw/bench_config.h"
#include "render/gl_context.h"
#include "render/scene.h"
#include "tracking/registration_scene.h"

namespace loupe::assembly {

struct WorkstationBenchOptions {
  std::filesystem::path bench_file;  // required
  bool simulate = false;             // simulate even when the file has a "hardware" section
  std::filesystem::path calibration_file;  // a calibration set; empty: none
  std::uint64_t seed = 1;                  // the simulated bench as made
  double um_per_px = 3.0;                  // paper 002's CCD-3 (its zoom)
  std::string procedure;  // "align000" | "peg002" | "": by the bench's cameras
  // The chessboard model (assets/models/chessboard.glb) paper 002's simulated bench shows CCD-3
  // when the calibration set has no intrinsics for it.
  std::filesystem::path calibration_target_model;
  void check() const;     // throws loupe::Error naming the bad option
};

// A part the live registration (Track) follows in a camera: paper 002's rod in CCD-3.
struct TrackedPart {
  std::string camera, model;
  tracking::SceneRegistrationOptions options;
};

// How the overlay's camera is known.
struct OverlayCamera {
  Camera camera;
  bool calibrated = false;
  std::string note;  // "uncalibrated (nominal)", "intrinsics from <file>, residual 0.21 px", ...
};

class WorkstationBench {
 public:
  virtual ~WorkstationBench() = default;
  virtual hw::Bench& bench() = 0;
  virtual const hw::BenchConfig& config() const = 0;
  // "align000" or "peg002": which paper's bench this is.
  virtual std::string paper_procedure() const = 0;
  // The procedures it offers, in the order an operator runs them ("jacobian calibration" before
  // "align000" when the set has no Jacobians).
  virtual std::vector<std::string> procedures() const = 0;
  // Makes one; throws loupe::Error saying why it cannot (a calibration it needs is missing).
  virtual std::unique_ptr<Procedure> make_procedure(const std::string& name, Session* session) = 0;
  // Told when a procedure made here finished (a Jacobian run's result serves align000 next).
  virtual void finished(Procedure& procedure) { (void)procedure; }
  // What Track registers on each live frame (none: the bench offers no live registration).
  virtual std::vector<TrackedPart> tracked_parts() const { return {}; }
  // The bench's clock for session records, when it has one.
  virtual std::optional<double> clock_s() const { return std::nullopt; }

  // What the operator sees overlaid: the nominal scene moved by the stages' travel so far (the
  // encoders against the bench file's initial positions), through the calibrated camera when the
  // calibration set has one.
  Scene overlay_scene() const { return overlay_scene_at(encoder_positions()); }
  // The same with the axes at `positions` (absolute, mm or rad; axes not given: initial), as a
  // replayed session had commanded them.
  Scene overlay_scene_at(const std::map<std::string, double>& positions) const;
  std::map<std::string, double> encoder_positions() const;
  OverlayCamera overlay_camera(const std::string& camera) const { return overlay_camera(camera, overlay_scene()); }
  OverlayCamera overlay_camera(const std::string& camera, const Scene& scene) const;
  const std::optional<calib::CalibrationSet>& calibration() const { return calibration_; }
  const std::filesystem::path& calibration_file() const { return calibration_file_; }

  // Reads the calibration set (at the start, and again after the wizard saved into it); throws
  // loupe::Error naming the file and key, leaving the one loaded before.
  void load_calibration(const std::filesystem::path& file);

 protected:
  std::optional<calib::CalibrationSet> calibration_;
  std::filesystem::path calibration_file_;
};

// Throws loupe::Error naming the file, the device or the option that is wrong.
std::unique_ptr<WorkstationBench> open_workstation_bench(const WorkstationBenchOptions& options, GlContext& context);

}  // namespace loupe::assembly
