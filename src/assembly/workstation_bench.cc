#include "assembly/workstation_bench.h"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <iomanip>
#include <sstream>

#include "assembly/align000_trial.h"
#include "assembly/expected_image.h"
#include "assembly/paper000_features.h"
#include "assembly/peg002_trial.h"
#include "core/error.h"
#include "hw/simulated_bench.h"

namespace loupe::assembly {
namespace {

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

// "2026-12-14T04:40:00Z, 5 days old" (the set's stamp and its age now); the stamp alone when it
// does not parse.
std::string stamp_and_age(const std::string& utc) {
  std::tm tm{};
  std::istringstream in(utc);
  in >> std::get_time(&tm, "%Y-%m-%dT%H:%M:%SZ");
  if (in.fail()) return utc;
  const double days = std::difftime(std::time(nullptr), timegm(&tm)) / 86400.0;
  std::ostringstream s;
  if (days < 1) {
    s << utc << ", " << std::lround(days * 24) << " h old";
  } else {
    s << utc << ", " << std::lround(days) << " days old";
  }
  return s.str();
}

bool has_camera(const hw::BenchConfig& config, const std::string& name) {
  const auto& cams = config.nominal.cameras;
  return std::any_of(cams.begin(), cams.end(), [&](const Camera& c) { return c.name == name; });
}

std::string paper_of(const hw::BenchConfig& config, const std::string& asked) {
  if (!asked.empty()) return asked;
  return has_camera(config, "CCD-3") ? "peg002" : "align000";
}

// Paper 002's simulated bench: the trial's bench as made, the carrier at its feeding position,
// and the chessboard views the trial's operator shows CCD-3 for the intrinsics.
class Peg002SimulatedBench : public WorkstationBench {
 public:
  Peg002SimulatedBench(const hw::BenchConfig& base, const WorkstationBenchOptions& o, GlContext& context) {
    Peg002TrialOptions to;
    to.um_per_px = o.um_per_px;
    to.calibration_target_model = o.calibration_target_model;
    trial_ = std::make_unique<Peg002Trial>(base, o.seed, to, &context, nullptr);
    options_ = to;
    if (!o.calibration_file.empty()) load_calibration(o.calibration_file);
  }
  hw::Bench& bench() override { return trial_->bench(); }
  const hw::BenchConfig& config() const override { return trial_->config(); }
  std::string paper_procedure() const override { return "peg002"; }
  std::vector<std::string> procedures() const override { return {"peg002"}; }
  std::unique_ptr<Procedure> make_procedure(const std::string& name, Session* session) override {
    if (name != "peg002") throw Error("the peg002 bench has no procedure '" + name + "' (it has: peg002)");
    // CCD-3's intrinsics from the calibration set (the wizard's step 1) when it has them; else the
    // trial's operator shows CCD-3 the chessboard first.
    const std::string& ccd3 = options_.procedure.ccd3;
    const calib::CameraIntrinsicsEntry* saved = nullptr;
    if (calibration_) {
      for (const calib::CameraCalibration& c : calibration_->cameras) {
        if (c.name == ccd3 && c.intrinsics) saved = &*c.intrinsics;
      }
    }
    if (saved != nullptr) {
      Peg002Calibration c;
      c.intrinsics = saved->intrinsics;
      return std::make_unique<Peg002Procedure>(trial_->bench(), trial_->config(), c, session, options_.procedure);
    }
    return std::make_unique<Peg002Procedure>(trial_->bench(), trial_->config(), trial_->calibration(), session,
                                             options_.procedure);
  }
  std::optional<double> clock_s() const override { return trial_->bench().world().clock().now_s(); }
  std::vector<TrackedPart> tracked_parts() const override {
    return {{options_.procedure.ccd3, options_.procedure.rod, options_.procedure.registration}};
  }

 private:
  std::unique_ptr<Peg002Trial> trial_;
  Peg002TrialOptions options_;
};

// Paper 000's simulated bench: the Jacobians come from the calibration set or from a Jacobian
// calibration run on this bench (the first procedure then).
class Align000SimulatedBench : public WorkstationBench {
 public:
  Align000SimulatedBench(const hw::BenchConfig& base, const WorkstationBenchOptions& o, GlContext& context) {
    trial_ = std::make_unique<Align000Trial>(base, o.seed, options_, &context, nullptr);
    if (!o.calibration_file.empty()) load_calibration(o.calibration_file);
    if (calibration_) jacobians_ = Align000Calibration::from_set(*calibration_);
  }
  hw::Bench& bench() override { return trial_->bench(); }
  const hw::BenchConfig& config() const override { return trial_->config(); }
  std::string paper_procedure() const override { return "align000"; }
  std::vector<std::string> procedures() const override { return {"jacobian calibration", "align000"}; }
  std::unique_ptr<Procedure> make_procedure(const std::string& name, Session* session) override {
    (void)session;  // the Jacobian run logs nothing of its own
    if (name == "jacobian calibration") {
      return std::make_unique<JacobianCalibrationRun>(trial_->bench(), trial_->config(), options_.jacobians);
    }
    if (name != "align000") {
      throw Error("the align000 bench has no procedure '" + name + "' (it has: jacobian calibration, align000)");
    }
    if (const auto m = jacobians_.missing(); !m.empty()) {
      std::string list;
      for (const auto& s : m) list += (list.empty() ? "" : ", ") + s;
      throw Error("align000 needs the image Jacobians (missing: " + list +
                  "): run the Jacobian calibration first, or open a calibration set that has them");
    }
    auto procedure = std::make_unique<Align000Procedure>(trial_->bench(), trial_->config(), jacobians_, session,
                                                         options_.procedure);
    procedure->set_expected_image(trial_->expected_image());
    return procedure;
  }
  void finished(Procedure& p) override {
    if (auto* run = dynamic_cast<JacobianCalibrationRun*>(&p); run && run->state() == ProcedureState::kSucceeded) {
      jacobians_ = Align000Calibration::from_run(run->result());
    }
  }
  std::optional<double> clock_s() const override { return trial_->bench().world().clock().now_s(); }

 private:
  Align000TrialOptions options_;
  std::unique_ptr<Align000Trial> trial_;
  Align000Calibration jacobians_;
};

// Real drivers (hardware/bench.h's open_bench). Procedures need their calibration from the set.
class HardwareWorkstationBench : public WorkstationBench {
 public:
  HardwareWorkstationBench(const hw::BenchConfig& config, const WorkstationBenchOptions& o, GlContext& context)
      : config_(config), paper_(paper_of(config, o.procedure)) {
    bench_ = hw::open_bench(config_, false);
    if (!o.calibration_file.empty()) load_calibration(o.calibration_file);
    // align000's expected images need each camera's optics: only where the bench file declares them.
    bool declared = !config_.cameras.empty();
    for (const hw::CameraImagingConfig& c : config_.cameras) declared = declared && !c.imaging.is_null();
    if (declared) imager_ = std::make_unique<ExpectedImager>(context, config_);
  }
  hw::Bench& bench() override { return *bench_; }
  const hw::BenchConfig& config() const override { return config_; }
  std::string paper_procedure() const override { return paper_; }
  std::vector<std::string> procedures() const override { return {paper_}; }
  std::vector<TrackedPart> tracked_parts() const override {
    if (paper_ != "peg002") return {};
    const Peg002Options o;
    return {{o.ccd3, o.rod, o.registration}};
  }
  std::unique_ptr<Procedure> make_procedure(const std::string& name, Session* session) override {
    if (name != paper_) throw Error("this bench has no procedure '" + name + "' (it has: " + paper_ + ")");
    if (!calibration_) {
      throw Error(name + " on a hardware bench needs a calibration set (--calibration FILE): none was opened");
    }
    if (name == "align000") {
      const Align000Calibration c = Align000Calibration::from_set(*calibration_);
      if (const auto m = c.missing(); !m.empty()) {
        throw Error("align000 needs the image Jacobians, which " + calibration_file_.string() + " lacks");
      }
      auto procedure = std::make_unique<Align000Procedure>(*bench_, config_, c, session, Align000Options::fast());
      if (imager_) procedure->set_expected_image(imager_->function());
      return procedure;
    }
    Peg002Calibration c;
    const auto& ccd3 = calibration_->camera(Peg002Options{}.ccd3);
    if (!ccd3.intrinsics) {
      throw Error("peg002 needs CCD-3's intrinsics, which " + calibration_file_.string() + " lacks");
    }
    c.intrinsics = ccd3.intrinsics->intrinsics;
    return std::make_unique<Peg002Procedure>(*bench_, config_, c, session, Peg002Options{});
  }

 private:
  hw::BenchConfig config_;
  std::string paper_;
  std::unique_ptr<hw::Bench> bench_;
  std::unique_ptr<ExpectedImager> imager_;  // null where the bench file declares no optics
};

}  // namespace

void WorkstationBenchOptions::check() const {
  if (bench_file.empty()) throw Error("workstation: a bench file is needed");
  if (!(um_per_px >= 3.0 && um_per_px <= 5.0)) throw Error("workstation: um_per_px must be in [3, 5]");
  if (!procedure.empty() && procedure != "align000" && procedure != "peg002") {
    throw Error("workstation: procedure must be align000 or peg002, got '" + procedure + "'");
  }
}

void WorkstationBench::load_calibration(const std::filesystem::path& file) {
  calibration_ = calib::load_calibration_set(file);
  calibration_file_ = file;
}

std::map<std::string, double> WorkstationBench::encoder_positions() const {
  hw::MotionLayer& motion = const_cast<WorkstationBench*>(this)->bench().motion();
  std::map<std::string, double> out;
  for (const auto& name : motion.axis_names()) out[name] = motion.status(name).position;
  return out;
}

Scene WorkstationBench::overlay_scene_at(const std::map<std::string, double>& positions) const {
  std::map<std::string, double> travel;
  for (const auto& stage : config().stages) {
    for (const auto& axis : stage.axes) {
      const auto it = positions.find(axis.drive.name);
      if (it != positions.end()) travel[axis.drive.name] = it->second - axis.drive.initial_position;
    }
  }
  return nominal_scene_after(config(), travel);
}

OverlayCamera WorkstationBench::overlay_camera(const std::string& name, const Scene& scene) const {
  OverlayCamera out;
  out.camera = scene.camera(name);
  // The zoom lens's setting is known to the lab; the nominal camera follows it.
  auto& self = *const_cast<WorkstationBench*>(this);
  if (const auto* sim = dynamic_cast<const hw::SimulatedBench*>(&self.bench())) {
    const double z = sim->world().zoom(name);
    if (out.camera.is_pinhole()) {
      PinholeIntrinsics k = out.camera.pinhole();
      k.fx *= z;
      k.fy *= z;
      k.s *= z;
      out.camera.intrinsics = k;
    } else {
      TelecentricIntrinsics t = out.camera.telecentric();
      t.sx *= z;
      t.sy *= z;
      out.camera.intrinsics = t;
    }
  }
  out.note = "uncalibrated (nominal)";
  if (!calibration_) return out;
  for (const auto& c : calibration_->cameras) {
    if (c.name != name) continue;
    if (c.virtual_camera) {
      PinholeIntrinsics k = PinholeIntrinsics::from_K(c.virtual_camera->K);
      if (c.intrinsics) k.distortion = c.intrinsics->intrinsics.distortion;
      out.camera.intrinsics = k;
      // The entry holds the camera at the stages' initial positions; it moves with the stage that
      // moved its nominal pose since (CCD-3 rides on the carrier).
      const Eigen::Isometry3d nominal_initial = overlay_scene_at({}).camera(name).cam_from_world;
      out.camera.cam_from_world = c.virtual_camera->cam_from_world * nominal_initial.inverse() * out.camera.cam_from_world;
      out.calibrated = true;
      out.note = "virtual camera, residual " + fixed(c.virtual_camera->residual_px, 2) + " px (" +
                 stamp_and_age(calibration_->created_utc) + ")";
    } else if (c.intrinsics && out.camera.is_pinhole()) {
      out.camera.intrinsics = c.intrinsics->intrinsics;
      out.calibrated = true;
      out.note = "intrinsics, rms " + fixed(c.intrinsics->avg_reprojection_error_px, 2) + " px, nominal pose (" +
                 stamp_and_age(calibration_->created_utc) + ")";
    }
  }
  return out;
}

std::unique_ptr<WorkstationBench> open_workstation_bench(const WorkstationBenchOptions& o, GlContext& context) {
  o.check();
  const hw::BenchConfig config = hw::load_bench_config(o.bench_file);
  if (config.hardware && !o.simulate) return std::make_unique<HardwareWorkstationBench>(config, o, context);
  if (paper_of(config, o.procedure) == "peg002") return std::make_unique<Peg002SimulatedBench>(config, o, context);
  return std::make_unique<Align000SimulatedBench>(config, o, context);
}

}  // namespace loupe::assembly
