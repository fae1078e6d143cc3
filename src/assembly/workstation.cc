#include "assembly/workstation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <sys/resource.h>
#include <unistd.h>

#include "assembly/calibration_set_update.h"
#include "core/error.h"
#include "core/log_observer.h"
#include "core/units.h"
#include "assembly/report_data.h"
#include "assembly/session_replay.h"
#include "assembly/view_jog.h"
#include "render/egl_context.h"
#include "tracking/line_extractor.h"
#include "tracking/silhouette_shift.h"

namespace loupe::assembly {
namespace {

// A folder for a new session that does not overwrite an earlier one: NAME, NAME_2, NAME_3, ...
std::filesystem::path fresh_folder(const std::filesystem::path& parent, const std::string& name) {
  std::filesystem::path p = parent / name;
  for (int k = 2; std::filesystem::exists(p); ++k) p = parent / (name + "_" + std::to_string(k));
  return p;
}

std::string folder_name(const std::string& procedure) {
  std::string s = procedure;
  for (char& c : s) {
    if (c == ' ') c = '_';
  }
  return s + "_session";
}

// Overlay colours: parts as rendered (shaded), edges in amber.
const cv::Scalar kEdgeColour(0, 200, 255);

}  // namespace

const char* to_string(OverlayMode mode) {
  switch (mode) {
    case OverlayMode::kShaded: return "shaded";
    case OverlayMode::kEdges: return "edges";
    case OverlayMode::kOff: return "off";
  }
  return "?";
}

struct Workstation::Replay {
  SessionLog log;
  std::vector<std::size_t> frames;  // indices of the frame records in log.records
};

Workstation::Workstation(WorkstationOptions options)
    : options_(std::move(options)), start_(std::chrono::steady_clock::now()) {
  live_ = options_.live;
  set_log_observer([this](LogLevel level, const std::string& text) {
    std::lock_guard lock(log_mutex_);
    log_.push_back({level, now_s(), text});
    while (static_cast<int>(log_.size()) > options_.log_lines) log_.pop_front();
  });
  // While a move waits for the operator the views stay live (on the procedure's worker).
  gate_.set_waiting_hook([this] {
    refresh_views();
    if (live_) grab_next_camera();
    publish_axes();
  });
  worker_ = std::thread([this] { worker_main(); });
}

Workstation::~Workstation() {
  gate_.cancel("the workstation is closing");
  stop_axes();
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (worker_.joinable()) worker_.join();
  set_log_observer({});
}

double Workstation::now_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

WorkstationState Workstation::state() const {
  std::lock_guard lock(mutex_);
  WorkstationState s = state_;
  // The motion layer's fault never waits on a device call: one the watchdog latched shows even
  // while the worker is stuck in the hung call. (motion_ is cleared under mutex_ before the bench
  // goes.)
  if (const hw::MotionLayer* m = motion_.load()) {
    if (auto f = m->fault()) s.fault = std::move(f);
  }
  if (s.procedure) {
    s.procedure->pending = gate_.pending();
    s.procedure->last_move = gate_.last_decided();
    s.procedure->step_mode = gate_.mode() == OperatorGate::Mode::kStep;
    s.procedure->paused = paused_;
  }
  return s;
}

CameraFeedState Workstation::feed(const std::string& camera) const {
  std::lock_guard lock(mutex_);
  const auto it = feeds_.find(camera);
  if (it == feeds_.end()) throw Error("workstation: no camera '" + camera + "'");
  return it->second;
}

std::vector<LogLine> Workstation::log_lines() const {
  std::lock_guard lock(log_mutex_);
  return {log_.begin(), log_.end()};
}

// ---------------------------------------------------------------------------------------------
// Commands from the UI thread

void Workstation::enqueue(std::function<void()> command, bool refused_during_procedure, const std::string& what) {
  if (refused_during_procedure && procedure_active_) {
    refuse(what + " refused: a procedure is running (abort it, or wait until it ends)");
    std::lock_guard lock(mutex_);
    ++state_.commands_queued;
    ++state_.commands_done;
    return;
  }
  {
    std::lock_guard lock(mutex_);
    ++state_.commands_queued;
    queue_.push_back(std::move(command));
  }
  wake_.notify_all();
}

void Workstation::refuse(const std::string& message) {
  LOUPE_LOG(kWarn, message);
  std::lock_guard lock(mutex_);
  state_.message = message;
  ++state_.message_seq;
}

void Workstation::set_view_window(const std::string& camera, const ViewWindow& window) {
  {
    std::lock_guard lock(mutex_);
    auto it = windows_.find(camera);
    if (it != windows_.end() && it->second == window) return;
    windows_[camera] = window;
  }
  wake_.notify_all();
}

void Workstation::set_overlay_mode(OverlayMode mode) {
  if (overlay_mode_.exchange(mode) == mode) return;
  wake_.notify_all();
}

void Workstation::jog(const std::string& axis, double delta) {
  enqueue([this, axis, delta] { motion_.load()->move_by(axis, delta); }, true, "jog of '" + axis + "'");
}

void Workstation::go_to(const std::string& axis, double target) {
  enqueue([this, axis, target] { motion_.load()->move_to(axis, target); }, true, "go-to of '" + axis + "'");
}

void Workstation::jog_in_view(const std::string& camera, const std::string& stage,
                              const Eigen::Vector3d& direction_in_camera, double distance_mm) {
  enqueue(
      [this, camera, stage, direction_in_camera, distance_mm] {
        const hw::StageConfig* sc = nullptr;
        for (const auto& st : bench_->config().stages) {
          if (st.name == stage) sc = &st;
        }
        if (sc == nullptr) throw Error("jog in " + camera + ": no stage '" + stage + "'");
        // A stage that carries the camera moves the view the other way.
        const bool carries_camera =
            std::find(sc->carries_cameras.begin(), sc->carries_cameras.end(), camera) != sc->carries_cameras.end();
        const auto travel = stage_travel_for_view_direction(*sc, bench_->overlay_camera(camera).camera,
                                                            direction_in_camera, carries_camera ? -distance_mm : distance_mm);
        hw::MotionLayer& m = *motion_.load();
        // Checked before any axis moves: a refusal leaves every axis where it was.
        for (const auto& [axis, d] : travel) {
          const hw::AxisLimits& l = m.limits(axis);
          const double target = m.status(axis).target + d;
          if (target < l.soft_min || target > l.soft_max) {
            throw Error("jog in " + camera + " refused: axis '" + axis + "' would leave its soft limits");
          }
          if (std::abs(d) > l.max_step) throw Error("jog in " + camera + " refused: axis '" + axis + "' step too large");
        }
        for (const auto& [axis, d] : travel) m.move_by(axis, d);
      },
      true, "jog in " + camera);
}

void Workstation::measure(const std::string& camera, const Eigen::Vector2d& pixel, bool second) {
  enqueue([this, camera, pixel, second] {
    const Scene scene = shown_scene();
    if (!ray_caster_) {
      ray_caster_ = std::make_unique<tracking::RayCaster>(scene);
    } else {
      ray_caster_->update_from(scene);
    }
    const OverlayCamera oc = bench_->overlay_camera(camera, bench_->overlay_scene());
    const tracking::RayHit hit = ray_caster_->cast_pixel(oc.camera, pixel);
    PointMeasurement p;
    p.camera = camera;
    p.pixel = pixel;
    p.hit = hit.hit;
    if (hit.hit) {
      p.model = ray_caster_->model_name(hit.model);
      p.part = ray_caster_->part_name(hit.model, hit.part);
      p.world_mm = hit.point_world;
      p.model_mm = hit.point_model;
    }
    LOUPE_LOG(kInfo, "measure " << camera << " (" << pixel.x() << ", " << pixel.y() << "): "
                                << (hit.hit ? p.model + "/" + p.part : std::string("nothing hit")));
    std::lock_guard lock(mutex_);
    (second ? state_.second_point : state_.first_point) = p;
    if (!second) state_.second_point.reset();
  });
}

void Workstation::open_replay(const std::filesystem::path& folder) {
  enqueue(
      [this, folder] {
        auto r = std::make_unique<Replay>();
        r->log = read_session(folder);
        for (std::size_t i = 0; i < r->log.records.size(); ++i) {
          const SessionRecord& rec = r->log.records[i];
          if (rec.kind != record_kind::kFrame) continue;
          const std::string cam = rec.payload.value("camera", std::string());
          if (!feeds_.count(cam)) {
            throw Error("replay of " + folder.string() + ": its camera '" + cam +
                        "' is not on this bench; open the window on the session's bench.json");
          }
          r->frames.push_back(i);
        }
        if (r->frames.empty()) throw Error("replay of " + folder.string() + ": the session saved no frames");
        replay_ = std::move(r);
        replaying_ = true;
        {
          std::lock_guard lock(mutex_);
          state_.replay = ReplayStatus{};
          state_.replay->folder = folder.string();
          state_.replay->frames = static_cast<int>(replay_->frames.size());
        }
        show_replay_frame(0);
        LOUPE_LOG(kInfo, "workstation: replaying " << folder.string() << " (" << replay_->frames.size() << " frames)");
      },
      true, "replay");
}

void Workstation::replay_step(int delta) {
  enqueue([this, delta] {
    if (!replay_) throw Error("replay: no session is open");
    int index = 0;
    {
      std::lock_guard lock(mutex_);
      index = state_.replay ? state_.replay->index : 0;
    }
    show_replay_frame(std::clamp(index + delta, 0, static_cast<int>(replay_->frames.size()) - 1));
  });
}

void Workstation::close_replay() {
  enqueue([this] {
    replay_.reset();
    shown_positions_.reset();
    replaying_ = false;
    std::lock_guard lock(mutex_);
    state_.replay.reset();
  });
}

void Workstation::show_replay_frame(int index) {
  const SessionRecord& frame = replay_->log.records[replay_->frames[index]];
  // The axis targets commanded up to this frame, from the bench file's initial positions.
  std::map<std::string, double> positions;
  for (const auto& stage : bench_->config().stages) {
    for (const auto& axis : stage.axes) positions[axis.drive.name] = axis.drive.initial_position;
  }
  nlohmann::json estimate;
  for (std::size_t i = 0; i < replay_->frames[index]; ++i) {
    const SessionRecord& r = replay_->log.records[i];
    if (r.kind == record_kind::kCommand && r.payload.contains("axis") && r.payload.contains("to")) {
      positions[r.payload["axis"].get<std::string>()] = r.payload["to"].get<double>();
    }
    if (r.kind == record_kind::kEstimate) estimate = r.payload;
  }
  SessionReplay reader(replay_->log);
  const cv::Mat image = tracking::to_grey8(reader.load_frame(frame), "replay frame");
  const std::string camera = frame.payload.value("camera", std::string());
  shown_positions_ = positions;
  publish_frame(camera, image, frame.payload.value("frame", 0));
  std::lock_guard lock(mutex_);
  ReplayStatus& s = *state_.replay;
  s.index = index;
  s.camera = camera;
  s.procedure = frame.context.procedure;
  s.stage = frame.context.stage;
  s.step = frame.context.step;
  s.bench_time_s = frame.bench_time_s;
  s.last_estimate = estimate;
}

void Workstation::set_tracking(bool on) {
  tracking_ = on;
  enqueue([this, on] {
    if (!on) corrections_.clear();
    std::lock_guard lock(mutex_);
    state_.tracking = on;
    if (!on) state_.track.clear();
  });
}

Scene Workstation::shown_scene() const {
  Scene scene = shown_positions_ ? bench_->overlay_scene_at(*shown_positions_) : bench_->overlay_scene();
  for (const auto& [model, correction] : corrections_) {
    // The models on the tracked model's stage move with it (paper 002's block with the rod).
    std::vector<std::string> together{model};
    for (const auto& stage : bench_->config().stages) {
      const auto& carried = stage.carries_models;
      if (std::find(carried.begin(), carried.end(), model) != carried.end()) together = carried;
    }
    for (auto& sm : scene.models) {
      if (std::find(together.begin(), together.end(), sm.name) != together.end()) {
        sm.world_from_model = correction * sm.world_from_model;
      }
    }
  }
  return scene;
}

std::optional<Eigen::Vector3d> Workstation::coarse_translation(const Scene& scene, const std::string& camera,
                                                              const TrackedPart& part, const cv::Mat& image) {
  Scene alone = scene;
  for (auto& sm : alone.models) sm.visible = sm.name == part.model;
  const Camera& cam = alone.camera(camera);
  RenderRequest req;
  req.color = false;
  req.edges = true;
  const RenderResult r = overlay_renderer_->render(alone, cam, req);
  const auto shift = tracking::find_silhouette_shift(image, r.edges);
  if (!shift) return std::nullopt;
  // The translation, within the registration's degrees of freedom, that moves the model's origin
  // by the shift in the image (numeric derivatives of the projection).
  const Eigen::Vector3d p = alone.model(part.model).world_from_model.translation();
  const Eigen::Vector2d p0 = cam.project(p);
  Eigen::Matrix<double, 2, 3> j = Eigen::Matrix<double, 2, 3>::Zero();
  for (int k = 0; k < 3; ++k) {
    if (part.options.servo.dof[k]) j.col(k) = (cam.project(p + 1e-3 * Eigen::Vector3d::Unit(k)) - p0) / 1e-3;
  }
  const Eigen::Vector3d dt = j.completeOrthogonalDecomposition().solve(shift->shift_px);
  if (!dt.allFinite()) return std::nullopt;
  LOUPE_LOG(kInfo, "track: " << part.model << " found " << shift->shift_px.norm() << " px from the overlay in "
                             << camera << " (score " << shift->score << ")");
  return dt;
}

void Workstation::track(const std::string& camera, const cv::Mat& image) {
  for (const TrackedPart& part : bench_->tracked_parts()) {
    if (part.camera != camera) continue;
    const auto t0 = std::chrono::steady_clock::now();
    const Scene scene = shown_scene();
    const Scene nominal = bench_->overlay_scene();
    // The overlay's camera (calibrated where the set has it) is the one registered through.
    Scene with_camera = scene;
    for (auto& c : with_camera.cameras) {
      if (c.name == camera) c = bench_->overlay_camera(camera, nominal).camera;
    }
    TrackStatus st;
    {
      std::lock_guard lock(mutex_);
      st = state_.track[camera];
    }
    st.model = part.model;
    ++st.frames;
    try {
      // The first frame (or after a lost one): a coarse search of the model's edges in the image
      // first, since the uncalibrated camera may put it beyond the servo's contour search.
      if (!corrections_.count(part.model) || st.lost) {
        if (const auto dt = coarse_translation(with_camera, camera, part, image)) {
          const Eigen::Isometry3d shift{Eigen::Translation3d(*dt)};
          corrections_[part.model] = shift * (corrections_.count(part.model) ? corrections_[part.model]
                                                                             : Eigen::Isometry3d::Identity());
          for (auto& sm : with_camera.models) {
            if (sm.name == part.model) sm.world_from_model = shift * sm.world_from_model;
          }
        }
      }
      const tracking::RegistrationResult r =
          tracking::register_scene_model(with_camera, camera, part.model, image, nullptr, part.options);
      st.lost = r.lost;
      st.lost_reason = r.lost_reason;
      st.e_av_px = r.e_av_px;
      st.iterations = r.iterations;
      if (!r.lost) {
        corrections_[part.model] = r.world_from_model * nominal.model(part.model).world_from_model.inverse();
      } else {
        ++st.lost_frames;
      }
    } catch (const std::exception& e) {
      st.lost = true;
      st.lost_reason = e.what();
      ++st.lost_frames;
    }
    st.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::lock_guard lock(mutex_);
    state_.track[camera] = st;
  }
}

void Workstation::stop_axes() {
  // Called from the UI thread (Abort): a controller that does not answer is reported, never thrown
  // into the window, and the other axes are still told.
  if (auto* m = motion_.load()) {
    for (const auto& axis : m->axis_names()) {
      try {
        m->stop(axis);
      } catch (const std::exception& e) {
        refuse("stopping axis '" + axis + "' failed: " + e.what());
      }
    }
  }
}

void Workstation::emergency_stop(const std::string& reason) {
  hw::MotionLayer* m = motion_.load();
  if (m != nullptr) m->emergency_stop(reason);
  gate_.cancel("emergency stop: " + reason);
  std::lock_guard lock(mutex_);
  if (m != nullptr) state_.fault = m->fault();
  if (!state_.fault) state_.fault = "emergency stop: " + reason;
}

void Workstation::clear_fault() {
  enqueue([this] {
    motion_.load()->reset();
    if (!procedure_active_) gate_.rearm();
    LOUPE_LOG(kInfo, "workstation: fault cleared by the operator");
  });
}

void Workstation::start_procedure(const std::string& name, bool step_mode) {
  enqueue(
      [this, name, step_mode] {
        if (wizard_ || virtual_wizard_) {
          throw Error("cannot start " + name + ": the calibration wizard is open (close it first)");
        }
        if (procedure_) finish_procedure();
        if (const auto f = motion_.load()->fault()) throw Error("cannot start " + name + ": fault latched (" + *f + ")");
        if (replay_) {  // back to the live bench
          replay_.reset();
          shown_positions_.reset();
          replaying_ = false;
          std::lock_guard lock(mutex_);
          state_.replay.reset();
        }
        gate_.rearm();
        gate_.set_mode(step_mode ? OperatorGate::Mode::kStep : OperatorGate::Mode::kRun);
        std::string session_dir;
        if (!options_.out_dir.empty()) {
          const std::filesystem::path dir = fresh_folder(options_.out_dir, folder_name(name));
          session_ = std::make_unique<Session>(dir);
          session_->copy_bench_file(bench_->config().file);
          if (!bench_->calibration_file().empty()) session_->copy_calibration_file(bench_->calibration_file());
          WorkstationBench* b = bench_.get();
          if (b->clock_s()) session_->set_bench_clock([b] { return *b->clock_s(); });
          session_dir = dir.string();
        }
        try {
          procedure_ = bench_->make_procedure(name, session_.get());
        } catch (...) {
          // Refused (a calibration it needs is missing): no session folder is left behind for it.
          if (session_) {
            session_->close();
            session_.reset();
            std::error_code ignored;
            std::filesystem::remove_all(session_dir, ignored);
          }
          throw;
        }
        procedure_->set_move_approver(&gate_);
        procedure_->set_frame_observer(
            [this](const std::string& camera, const cv::Mat& image) { publish_frame(camera, image, 0); });
        abort_requested_ = false;
        paused_ = false;
        procedure_active_ = true;
        {
          std::lock_guard lock(mutex_);
          state_.procedure = ProcedureStatus{};
          state_.procedure->session_dir = session_dir;
        }
        publish_procedure();
        LOUPE_LOG(kInfo, "workstation: " << name << " started (" << (step_mode ? "step" : "run") << " mode)"
                                         << (session_dir.empty() ? "" : ", session " + session_dir));
      },
      true, "starting " + name);
}

void Workstation::set_step_mode(bool step_mode) {
  gate_.set_mode(step_mode ? OperatorGate::Mode::kStep : OperatorGate::Mode::kRun);
}

void Workstation::pause_procedure() { paused_ = true; }
void Workstation::resume_procedure() {
  paused_ = false;
  wake_.notify_all();
}

void Workstation::abort_procedure(const std::string& reason) {
  if (!procedure_active_) return;
  abort_requested_ = true;
  stop_axes();
  gate_.cancel(reason);
  enqueue([this, reason] {
    if (procedure_ && !is_finished(procedure_->state())) procedure_->abort(reason);
  });
}

bool Workstation::accept_move(const std::optional<AxisTargets>& edited) {
  const auto pending = gate_.pending();
  if (!pending) return false;
  if (edited) {
    hw::MotionLayer* m = motion_.load();
    for (const auto& [axis, target] : *edited) {
      const hw::AxisLimits& l = m->limits(axis);
      double planned = target;
      for (const auto& t : pending->targets) {
        if (t.first == axis) planned = t.second;
      }
      std::string why;
      if (!std::isfinite(target)) why = "not a number";
      else if (target < l.soft_min || target > l.soft_max) why = "outside the soft limits";
      // The edit may not move further from the planned target than one maximum step.
      else if (std::abs(target - planned) > l.max_step) why = "further from the planned target than one maximum step";
      if (!why.empty()) {
        refuse("edited move refused: axis '" + axis + "' " + why);
        return false;
      }
    }
  }
  return gate_.accept(edited);
}

bool Workstation::reject_move(const std::string& reason) { return gate_.reject(reason); }

// ---------------------------------------------------------------------------------------------
// The calibration wizard

void Workstation::open_wizard(const std::string& camera, const std::optional<calib::BoardSpec>& board) {
  enqueue(
      [this, camera, board] {
        if (replay_) throw Error("calibration wizard: close the replay first");
        const std::filesystem::path set_file = calibration_set_file();
        wizard_.reset();
        virtual_wizard_.reset();
        {
          std::lock_guard lock(mutex_);
          state_.virtual_wizard.reset();
        }
        wizard_ =
            std::make_unique<WorkstationWizard>(*bench_, camera, options_.calibration_target_model, set_file, board);
        LOUPE_LOG(kInfo, "calibration wizard: " << camera << " (saves into " << set_file.string() << ")");
        publish_wizard();
      },
      true, "calibration wizard");
}

std::filesystem::path Workstation::calibration_set_file() const {
  std::filesystem::path set_file = bench_->calibration_file();
  if (set_file.empty() && !options_.out_dir.empty()) set_file = options_.out_dir / "calibration.yml";
  if (set_file.empty()) throw Error("calibration wizard: nowhere to save: start with --calibration FILE or --out DIR");
  return set_file;
}

void Workstation::save_jacobians() {
  enqueue(
      [this] {
        if (!last_jacobians_) throw Error("save the Jacobians: run the Jacobian calibration first");
        const std::filesystem::path set_file = calibration_set_file();
        const calib::ImageJacobiansEntry entry = jacobians_entry(*last_jacobians_);
        try {
          update_calibration_set(set_file, bench_->config().name, [&](calib::CalibrationSet& set) { set.jacobians = entry; });
        } catch (const Error& e) {
          throw Error(std::string("the Jacobians were ") + e.what());
        }
        bench_->load_calibration(set_file);
        LOUPE_LOG(kInfo, "workstation: the Jacobians saved into " << set_file.string());
        last_jacobians_.reset();
        std::lock_guard lock(mutex_);
        state_.jacobians_summary.clear();
        state_.jacobians_saved = set_file.string();
        state_.calibration_file = set_file.string();
      },
      true, "save the Jacobians");
}

void Workstation::close_wizard() {
  enqueue([this] {
    wizard_.reset();
    virtual_wizard_.reset();
    std::lock_guard lock(mutex_);
    state_.wizard.reset();
    state_.virtual_wizard.reset();
  });
}

std::string Workstation::wizard_camera() const {
  if (wizard_) return wizard_->camera();
  if (virtual_wizard_) return virtual_wizard_->camera();
  return "";
}

void Workstation::open_virtual_wizard(const std::string& camera) {
  enqueue(
      [this, camera] {
        if (replay_) throw Error("calibration wizard: close the replay first");
        const std::filesystem::path set_file = calibration_set_file();
        auto w = std::make_unique<VirtualCameraWizard>(*bench_, camera, set_file);
        // Step 1 lets go of the target (the bench's parts come back into view).
        wizard_.reset();
        virtual_wizard_ = std::move(w);
        // Its first frame is the next one grabbed: the last may still show step 1's chessboard.
        LOUPE_LOG(kInfo, "calibration wizard, virtual camera: " << camera << " (saves into " << set_file.string() << ")");
        std::lock_guard lock(mutex_);
        state_.wizard.reset();
        state_.virtual_wizard = virtual_wizard_->status();
      },
      true, "calibration wizard");
}

void Workstation::virtual_command(const std::string& what, std::function<void(VirtualCameraWizard&)> fn) {
  enqueue([this, what, fn = std::move(fn)] {
    if (!virtual_wizard_) throw Error(what + ": the virtual camera step of the wizard is not open");
    try {
      fn(*virtual_wizard_);
    } catch (const std::exception& e) {
      std::lock_guard lock(mutex_);
      state_.virtual_wizard = virtual_wizard_->status();
      state_.virtual_wizard->error = e.what();
      throw;
    }
    std::lock_guard lock(mutex_);
    state_.virtual_wizard = virtual_wizard_->status();
  });
}

void Workstation::virtual_find_pairs() {
  virtual_command("find pairs", [](VirtualCameraWizard& w) { w.find_pairs(); });
}
void Workstation::virtual_accept(int pair, bool on) {
  virtual_command("accept", [pair, on](VirtualCameraWizard& w) { w.set_accepted(static_cast<std::size_t>(std::max(pair, 0)), on); });
}
void Workstation::virtual_pick_edge(const Eigen::Vector2d& pixel) {
  virtual_command("pick an edge", [pixel](VirtualCameraWizard& w) { w.pick_edge(pixel); });
}
void Workstation::virtual_make_pair(const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
  virtual_command("make a pair", [p, q](VirtualCameraWizard& w) { w.make_pair(p, q); });
}
void Workstation::virtual_solve() {
  virtual_command("calibrate the virtual camera", [](VirtualCameraWizard& w) { w.solve(); });
}
void Workstation::virtual_save() {
  virtual_command("save the virtual camera", [this](VirtualCameraWizard& w) {
    w.save();
    show_calibration_of(w.camera());
  });
}

void Workstation::show_calibration_of(const std::string& camera) {
  const OverlayCamera oc = bench_->overlay_camera(camera);
  std::lock_guard lock(mutex_);
  feeds_[camera].calibrated = oc.calibrated;
  feeds_[camera].calibration_note = oc.note;
  state_.calibration_file = bench_->calibration_file().string();
}

void Workstation::wizard_command(const std::string& what, std::function<void(WorkstationWizard&)> fn) {
  enqueue([this, what, fn = std::move(fn)] {
    if (!wizard_) throw Error(what + ": the calibration wizard is not open");
    fn(*wizard_);
    publish_wizard();
  });
}

void Workstation::wizard_place(int suggestion) {
  wizard_command("place", [suggestion](WorkstationWizard& w) { w.place(suggestion); });
}
void Workstation::wizard_auto(bool on) {
  wizard_command("auto", [on](WorkstationWizard& w) { w.set_auto(on); });
}
void Workstation::wizard_capture() {
  wizard_command("capture", [](WorkstationWizard& w) { w.capture_next(); });
}
void Workstation::wizard_drop(int view) {
  wizard_command("drop", [view](WorkstationWizard& w) { w.drop(static_cast<std::size_t>(std::max(view, 0))); });
}
void Workstation::wizard_undo() {
  wizard_command("undo", [](WorkstationWizard& w) { w.undo(); });
}
void Workstation::wizard_select(int view) {
  wizard_command("select", [view](WorkstationWizard& w) { w.select_view(view); });
}
void Workstation::wizard_solve() {
  wizard_command("calibrate", [](WorkstationWizard& w) { w.solve(); });
}
void Workstation::wizard_apply_advice(int index) {
  wizard_command("apply advice", [index](WorkstationWizard& w) { w.apply_advice(static_cast<std::size_t>(std::max(index, 0))); });
}
void Workstation::wizard_save() {
  wizard_command("save", [this](WorkstationWizard& w) {
    w.save();
    show_calibration_of(w.camera());
  });
}

void Workstation::publish_wizard() {
  if (!wizard_) return;
  wizard_->poll();
  WizardStatus s = wizard_->status();
  std::lock_guard lock(mutex_);
  state_.wizard = std::move(s);
}

Scene Workstation::overlay_scene() {
  Scene scene;
  run_on_worker([&](WorkstationBench&) { scene = shown_scene(); });
  return scene;
}

void Workstation::run_on_worker(const std::function<void(WorkstationBench&)>& fn) {
  std::mutex m;
  std::condition_variable cv;
  bool done = false;
  std::exception_ptr error;
  enqueue([&] {
    try {
      if (!bench_) throw Error("workstation: the bench is not open");
      fn(*bench_);
    } catch (...) {
      error = std::current_exception();
    }
    std::lock_guard lock(m);
    done = true;
    cv.notify_all();
  });
  std::unique_lock lock(m);
  cv.wait(lock, [&] { return done; });
  if (error) std::rethrow_exception(error);
}

// ---------------------------------------------------------------------------------------------
// The worker

void Workstation::worker_main() {
  // The worker forms images and steps procedures as fast as it can; the UI thread must keep its
  // frame time whatever the load. Below-normal priority for this thread and the threads it starts
  // (OpenCV's pool, llvmpipe's rasterisers for its context inherit it); Linux nice is per thread.
  if (setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), 10) != 0) {
    LOUPE_LOG(kDebug, "workstation: could not lower the worker's priority");
  }
  open_bench();
  while (true) {
    {
      std::unique_lock lock(mutex_);
      if (stop_) break;
    }
    drain_commands();
    refresh_views();
    if (bench_ && procedure_active_ && !paused_) {
      step_procedure();
      continue;
    }
    if (bench_) {
      const double now = now_s();
      if (bench_->bench().simulated()) {
        // The world's clock follows the wall clock while idle (at most 0.25 s per turn).
        bench_->bench().wait(std::clamp(now - last_advance_s_, 0.0, 0.25));
      } else {
        bench_->bench().motion().poll();
      }
      last_advance_s_ = now;
      refresh_views();
      if (live_ && !replaying_) grab_next_camera();
      if (wizard_) publish_wizard();
      // A hardware axis's status is a round trip on its serial line: 20 times a second is plenty.
      if (bench_->bench().simulated() || now - last_axes_s_ >= 0.05) {
        publish_axes();
        last_axes_s_ = now;
      }
    }
    std::unique_lock lock(mutex_);
    const bool idle = !bench_ || !live_ || state_.cameras.empty();
    wake_.wait_for(lock, std::chrono::milliseconds(idle ? 20 : 1), [this] { return stop_ || !queue_.empty(); });
  }
  // Leave the bench safe and the session closed.
  try {
    if (procedure_ && !is_finished(procedure_->state())) procedure_->abort("the workstation closed");
    finish_procedure();
  } catch (const std::exception& e) {
    LOUPE_LOG(kError, "workstation: closing the procedure: " << e.what());
  }
  {
    std::lock_guard lock(mutex_);
    motion_ = nullptr;
  }
  wizard_.reset();
  virtual_wizard_.reset();
  replay_.reset();
  procedure_.reset();
  bench_.reset();
  overlay_renderer_.reset();
  context_.reset();
}

void Workstation::open_bench() {
  try {
    context_ = EglContext::create();
    overlay_renderer_ = std::make_unique<Renderer>(*context_);
    WorkstationBenchOptions bench_options = options_.bench;
    if (bench_options.calibration_target_model.empty()) {
      bench_options.calibration_target_model = options_.calibration_target_model;
    }
    bench_ = open_workstation_bench(bench_options, *context_);
    hw::Bench& b = bench_->bench();
    motion_ = &b.motion();
    // Each feed's calibration is known before the window is told that the bench is ready.
    std::map<std::string, OverlayCamera> overlay;
    for (const auto& cam : b.camera_names()) overlay.emplace(cam, bench_->overlay_camera(cam));
    std::lock_guard lock(mutex_);
    state_.ready = true;
    state_.bench_name = b.name();
    state_.simulated = b.simulated();
    state_.paper = bench_->paper_procedure();
    state_.cameras = b.camera_names();
    state_.procedures = bench_->procedures();
    state_.calibration_file = bench_->calibration_file().string();
    state_.calibration_target_model = options_.calibration_target_model.string();
    for (const auto& cam : state_.cameras) {
      CameraFeedState f;
      f.camera = cam;
      f.sensor = b.camera(cam).sensor_size();
      f.calibrated = overlay.at(cam).calibrated;
      f.calibration_note = overlay.at(cam).note;
      feeds_[cam] = f;
      if (!windows_.count(cam)) windows_[cam] = ViewWindow::whole(f.sensor, options_.default_view);
    }
  } catch (const std::exception& e) {
    LOUPE_LOG(kError, "workstation: cannot open the bench: " << e.what());
    std::lock_guard lock(mutex_);
    state_.ready = false;
    state_.error = e.what();
    return;
  }
  last_advance_s_ = now_s();
  publish_axes();
  LOUPE_LOG(kInfo, "workstation: bench '" << state_.bench_name << "' open ("
                                          << (state_.simulated ? "simulated" : "hardware") << ")");
}

void Workstation::drain_commands() {
  while (true) {
    std::function<void()> command;
    {
      std::lock_guard lock(mutex_);
      if (queue_.empty()) return;
      command = std::move(queue_.front());
      queue_.pop_front();
    }
    try {
      if (!bench_) throw Error("the bench is not open: " + state().error);
      command();
    } catch (const std::exception& e) {
      refuse(e.what());
    }
    publish_axes();
    std::lock_guard lock(mutex_);
    ++state_.commands_done;
  }
}

void Workstation::step_procedure() {
  procedure_->step();
  if (abort_requested_ && !is_finished(procedure_->state())) procedure_->abort("aborted by the operator");
  publish_axes();
  // A finished procedure is published by finish_procedure, once what it leaves is in place: the
  // window saw a Jacobian run finished with its summary still empty (GuiOnPaper000Bench failed so once).
  if (is_finished(procedure_->state())) finish_procedure();
  else publish_procedure();
}

void Workstation::finish_procedure() {
  if (!procedure_) return;
  const std::string name = procedure_->name();
  LOUPE_LOG(kInfo, "workstation: " << name << " " << to_string(procedure_->state())
                                   << (procedure_->reason().empty() ? "" : ": " + procedure_->reason()));
  bench_->finished(*procedure_);
  if (auto* run = dynamic_cast<JacobianCalibrationRun*>(procedure_.get()); run && run->state() == ProcedureState::kSucceeded) {
    // Step 3 of the wizard: what the run found, offered for the calibration set.
    last_jacobians_ = run->result();
    const JacobianCalibrationResult& r = *last_jacobians_;
    const JacobianConditioning c = jacobian_conditioning(r);
    std::vector<std::string> lines;
    char text[200];
    std::snprintf(text, sizeof text, "J1 rms %.3g mrad (%d samples), J2 rms %.3g px (%d), J3 rms %.3g px (%d)",
                  1000 * r.j1_fit.rms_residual, r.j1_fit.samples_fitted, r.j2_fit.rms_residual, r.j2_fit.samples_fitted,
                  r.j3_fit.rms_residual, r.j3_fit.samples_fitted);
    lines.push_back(text);
    std::snprintf(text, sizeof text, "condition numbers: J1 %.3g, J3 %.3g", c.j1, c.j3);
    lines.push_back(text);
    if (r.rotation_check) {
      std::snprintf(text, sizeof text, "V.B check: %.3f deg commanded, %.3f deg recovered", rad_to_deg(r.rotation_check->commanded),
                    rad_to_deg(r.rotation_check->recovered.x()));
      lines.push_back(text);
    }
    if (r.translation_check) {
      std::snprintf(text, sizeof text, "V.B check: %.1f um commanded, %.1f um recovered", 1000 * r.translation_check->commanded,
                    1000 * r.translation_check->recovered.x());
      lines.push_back(text);
    }
    if (!r.optical_axis_note.empty()) lines.push_back("optical axes: " + r.optical_axis_note);
    std::string signs = "sign check against the bench file (cosine of fitted and nominal columns):";
    for (const AxisSignCheck& a : r.sign_checks) {
      std::snprintf(text, sizeof text, " %s %+.2f", a.axis.c_str(), a.cosine);
      signs += a.note.empty() ? text : " " + a.axis + " (" + a.note + ")";
    }
    lines.push_back(signs);
    for (const AxisSignCheck& a : r.sign_checks) {
      if (a.note.empty() && !a.agrees) {
        lines.push_back("AXIS " + a.axis + " MOVES THE IMAGES AGAINST THE BENCH FILE: its direction is reversed (wiring, the "
                        "controller's sign or the bench file); check it before aligning");
      }
    }
    std::lock_guard lock(mutex_);
    state_.jacobians_summary = lines;
    state_.jacobians_saved.clear();
  }
  if (session_) {
    const std::filesystem::path dir = session_->folder();
    session_->close();
    session_.reset();
    write_report(dir, *procedure_);
  }
  publish_procedure();
  procedure_active_ = false;
  procedure_.reset();
  // Another procedure may run next: the gate forgets this one's cancellation.
  gate_.rearm();
}

void Workstation::write_report(const std::filesystem::path& session_dir, const Procedure& p) {
  // The report `loupe run` writes, from the session just closed: the steps per stage, the
  // estimates plotted against the cycle with the truth beside them where the bench has one.
  try {
    RunReport report = run_report_from_session(read_session(session_dir), p.name(),
                                               p.state() == ProcedureState::kSucceeded, p.reason(),
                                               "loupe gui: " + p.name());
    report.notes.push_back("Run from the operator's window on '" + state().bench_name + "'.");
    write_run_report(session_dir, report);
    std::lock_guard lock(mutex_);
    if (state_.procedure) state_.procedure->report = (session_dir / "report.html").string();
  } catch (const std::exception& e) {
    LOUPE_LOG(kWarn, "workstation: the report of " << session_dir.string() << " could not be written: " << e.what());
  }
}

void Workstation::publish_procedure() {
  if (!procedure_) return;
  std::lock_guard lock(mutex_);
  if (!state_.procedure) state_.procedure = ProcedureStatus{};
  ProcedureStatus& p = *state_.procedure;
  p.name = procedure_->name();
  p.state = procedure_->state();
  p.stage = procedure_->stage();
  p.reason = procedure_->reason();
  p.steps = procedure_->steps();
  p.checklist = procedure_->checklist();
  p.last_estimate = procedure_->last_estimate();
  p.history = procedure_->history();
  p.feature_lines = procedure_->feature_lines();
  p.abort_requested = abort_requested_;
  if (const auto* run = dynamic_cast<const JacobianCalibrationRun*>(procedure_.get())) {
    const JacobianCalibrationResult& r = run->progress();
    JacobianLiveShown live;
    live.rotation_axes = r.rotation_axes;
    live.translation_axes = r.translation_axes;
    live.rotation_samples = r.rotation_samples;
    live.translation_samples = r.translation_samples;
    live.done = run->measurements_done();
    live.total = run->total_measurements();
    p.jacobian_live = std::move(live);
  }
}

void Workstation::publish_axes() {
  if (!bench_) return;
  hw::Bench& b = bench_->bench();
  hw::MotionLayer& m = b.motion();
  std::vector<AxisState> axes;
  for (const auto& stage : b.stages()) {
    for (const auto& name : stage.axes) {
      AxisState a;
      a.name = name;
      a.stage = stage.name;
      a.role = stage.role;
      a.kind = m.kind(name);
      a.limits = m.limits(name);
      try {
        a.status = m.status(name);
      } catch (const std::exception& e) {
        a.status.fault = true;
        a.status.fault_reason = e.what();
      }
      axes.push_back(a);
    }
  }
  const auto fault = m.fault();
  const auto clock = bench_->clock_s();
  std::lock_guard lock(mutex_);
  state_.axes = std::move(axes);
  state_.fault = fault;
  state_.bench_clock_s = clock;
}

void Workstation::grab_next_camera() {
  std::vector<std::string> cameras;
  {
    std::lock_guard lock(mutex_);
    cameras = state_.cameras;
  }
  if (cameras.empty()) return;
  const std::string open = wizard_camera();
  const std::string cam = !open.empty() ? open : cameras[next_camera_++ % cameras.size()];
  {
    // A failing camera is retried once a second, not every turn.
    std::lock_guard lock(mutex_);
    const CameraFeedState& f = feeds_[cam];
    if (!f.error.empty() && now_s() - f.error_since_s < 1.0) return;
  }
  try {
    hw::Frame frame = bench_->bench().camera(cam).grab();
    if (frame.image.empty()) throw Error("camera '" + cam + "' delivered an empty frame");
    const cv::Mat grey = tracking::to_grey8(frame.image, "camera '" + cam + "'");
    if (tracking_ && !procedure_active_) track(cam, grey);
    publish_frame(cam, grey, frame.frame_id);
    if (wizard_) {
      wizard_->on_frame(frame);
      publish_wizard();
    }
    if (virtual_wizard_) {
      virtual_wizard_->on_frame(grey);
      std::lock_guard lock(mutex_);
      state_.virtual_wizard = virtual_wizard_->status();
    }
  } catch (const std::exception& e) {
    std::lock_guard lock(mutex_);
    CameraFeedState& f = feeds_[cam];
    if (f.error.empty()) {
      f.error_since_s = now_s();
      LOUPE_LOG(kWarn, "workstation: camera '" << cam << "': " << e.what());
    }
    f.error = e.what();
  }
}

void Workstation::publish_frame(const std::string& camera, const cv::Mat& image, std::uint64_t frame_id) {
  last_full_[camera] = image;
  ViewWindow window;
  {
    std::lock_guard lock(mutex_);
    window = windows_.count(camera) ? windows_[camera] : ViewWindow::whole(image.size(), options_.default_view);
  }
  auto view = std::make_shared<ViewImage>(make_view(camera, image, window));
  view->frame_id = frame_id;
  auto full = std::make_shared<const cv::Mat>(image);
  const double t = now_s();
  std::lock_guard lock(mutex_);
  CameraFeedState& f = feeds_[camera];
  if (f.last_frame_s >= 0) {
    const double dt = std::max(1e-3, t - f.last_frame_s);
    f.fps = f.fps > 0 ? 0.7 * f.fps + 0.3 / dt : 1.0 / dt;
  }
  f.last_frame_s = t;
  f.error.clear();
  f.error_since_s = -1;
  f.view = std::move(view);
  f.full = std::move(full);
}

void Workstation::refresh_views() {
  const OverlayMode mode = overlay_mode_;
  for (const auto& [camera, frame] : last_full_) {
    bool stale = false;
    {
      std::lock_guard lock(mutex_);
      const auto& view = feeds_[camera].view;
      const auto w = windows_.find(camera);
      stale = view && ((w != windows_.end() && !(clamp_view_window(w->second, frame.size()) == view->window)) ||
                       view->mode != mode);
    }
    if (stale) republish(camera);
  }
}

void Workstation::republish(const std::string& camera) {
  const auto it = last_full_.find(camera);
  if (it == last_full_.end()) return;
  ViewWindow window;
  {
    std::lock_guard lock(mutex_);
    window = windows_[camera];
  }
  auto view = std::make_shared<ViewImage>(make_view(camera, it->second, window));
  std::lock_guard lock(mutex_);
  CameraFeedState& f = feeds_[camera];
  if (f.view) {
    view->frame_id = f.view->frame_id;
    view->grabbed_s = f.view->grabbed_s;
  }
  f.view = std::move(view);
}

ViewImage Workstation::make_view(const std::string& camera, const cv::Mat& image, const ViewWindow& requested) {
  ViewImage v;
  v.window = clamp_view_window(requested, image.size());
  v.image = reduce_to_view(image, v.window);
  v.grabbed_s = now_s();
  const OverlayMode mode = overlay_mode_;
  v.mode = mode;
  if (mode == OverlayMode::kOff) return v;
  try {
    const Scene scene = shown_scene();
    // The camera as the bench's kinematics put it (a tracked part's correction moves parts only).
    const OverlayCamera oc = bench_->overlay_camera(
        camera, shown_positions_ ? bench_->overlay_scene_at(*shown_positions_) : bench_->overlay_scene());
    const Camera in_view = camera_in_view(oc.camera, v.window);
    RenderRequest req;
    req.color = mode == OverlayMode::kShaded;
    req.mask = mode == OverlayMode::kShaded;
    req.edges = mode == OverlayMode::kEdges;
    const RenderResult r = overlay_renderer_->render(scene, in_view, req);
    cv::Mat bgra(v.window.view_size, CV_8UC4, cv::Scalar::all(0));
    if (mode == OverlayMode::kShaded) {
      cv::Mat colour;
      cv::cvtColor(r.color, colour, cv::COLOR_BGR2BGRA);
      colour.copyTo(bgra, r.mask);
    } else {
      bgra.setTo(cv::Scalar(kEdgeColour[0], kEdgeColour[1], kEdgeColour[2], 255), r.edges);
    }
    v.overlay = bgra;
    // Datums: the named points of every model, where they fall in the view.
    for (const SceneModel& sm : scene.models) {
      for (const Datum& d : sm.model->datums) {
        Eigen::Vector3d p = d.point;
        if (d.kind == Datum::Kind::kSegment) p = 0.5 * (d.point + d.other);
        const Eigen::Vector3d w = sm.world_from_model * p;
        const Eigen::Vector2d px = in_view.project(w);
        if (!px.allFinite() || px.x() < 0 || px.y() < 0 || px.x() >= in_view.width || px.y() >= in_view.height) continue;
        // One label where several datums crowd (a view of the whole bench shows many).
        const bool crowded = std::any_of(v.labels.begin(), v.labels.end(),
                                         [&](const OverlayLabel& l) { return (l.view_px - px).norm() < 14.0; });
        if (crowded || v.labels.size() >= 16) continue;
        v.labels.push_back({sm.name + "/" + d.name, w, px});
      }
    }
  } catch (const std::exception& e) {
    LOUPE_LOG(kWarn, "workstation: overlay of '" << camera << "': " << e.what());
  }
  return v;
}


}  // namespace loupe::assembly
