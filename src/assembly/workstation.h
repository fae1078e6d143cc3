#pragma once
// The workstation model (DESIGN.md, "The workstation"): everything the operator's window shows
// and does, without the window, so that tests drive it directly. It owns one worker thread that
// opens the bench (its cameras render on the worker's OpenGL context), grabs the cameras in turn
// and hands over the newest frame of each already reduced to its view with the AR overlay, carries
// out stage commands through the motion layer, and steps the running procedure. The UI thread
// only reads copies of the state and queues commands; nothing it calls waits for a grab, a move or
// a procedure cycle. The emergency stop goes to the motion layer at once, never behind the queue.
//
// On the simulated bench all cameras share the bench's one OpenGL context and clock, so one worker
// grabs them in turn (DESIGN.md's "a worker per camera feed" would serialise on that context
// anyway); between grabs the world's clock follows the wall clock so that jogged stages move.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "assembly/jacobian_calibration_run.h"
#include "assembly/operator_gate.h"
#include "assembly/procedure.h"
#include "assembly/view_window.h"
#include "assembly/workstation_bench.h"
#include "assembly/virtual_camera_wizard.h"
#include "assembly/workstation_wizard.h"
#include "core/log.h"
#include "hw/bench.h"
#include "render/renderer.h"
#include "tracking/ray_caster.h"

namespace loupe::assembly {

enum class OverlayMode { kShaded, kEdges, kOff };
const char* to_string(OverlayMode mode);

struct OverlayLabel {
  std::string text;             // "model/datum"
  Eigen::Vector3d world_mm;     // its world coordinates (nominal kinematics)
  Eigen::Vector2d view_px;      // where in the view
};

// One frame of a view, immutable once published.
struct ViewImage {
  cv::Mat image;    // 8-bit grey or BGR, window.view_size
  cv::Mat overlay;  // BGRA of the same size (alpha 0 where nothing is drawn); empty: none
  ViewWindow window;
  OverlayMode mode = OverlayMode::kShaded;  // what the overlay was made for
  std::vector<OverlayLabel> labels;
  std::uint64_t frame_id = 0;
  double grabbed_s = 0.0;  // workstation clock (seconds since it started)
};

struct CameraFeedState {
  std::string camera;
  cv::Size sensor;
  std::shared_ptr<const ViewImage> view;  // null before the first frame
  std::shared_ptr<const cv::Mat> full;    // the newest frame at full size (the pixel readout)
  double fps = 0.0;
  double last_frame_s = -1.0;  // workstation clock; -1: none yet
  std::string error;           // the camera's last failure ("" while it delivers)
  double error_since_s = -1.0;
  bool calibrated = false;
  std::string calibration_note;
};

struct AxisState {
  std::string name, stage;
  hw::StageRole role = hw::StageRole::kOther;
  hw::AxisKind kind = hw::AxisKind::kTranslation;
  hw::AxisStatus status;
  hw::AxisLimits limits;
};

// A Jacobian calibration run's measured moves so far: the wizard's step 3 plots each axis's
// measured image change against the move commanded.
struct JacobianLiveShown {
  std::vector<std::string> rotation_axes, translation_axes;
  std::vector<calib::JacobianSample> rotation_samples, translation_samples;
  int done = 0, total = 0;  // measured moves
};

struct ProcedureStatus {
  std::string name;
  ProcedureState state = ProcedureState::kReady;
  std::string stage, reason;
  int steps = 0;
  std::vector<std::string> checklist;
  nlohmann::json last_estimate;
  std::vector<nlohmann::json> history;
  std::vector<FeatureLineShown> feature_lines;  // of the last measurement
  std::optional<PendingMove> pending;    // waiting for the operator (Step mode)
  std::optional<PendingMove> last_move;  // the last one decided
  bool step_mode = false;
  bool abort_requested = false;
  bool paused = false;  // between cycles, at the operator's request
  std::string session_dir;
  std::string report;  // report.html in the session folder, once the procedure finished
  std::optional<JacobianLiveShown> jacobian_live;  // while a Jacobian calibration runs (and after)
};

// A point measured by clicking a view: the ray of the pixel through the overlay's camera cast
// into the overlay's scene (Embree, tracking/ray_caster.h).
struct PointMeasurement {
  std::string camera;
  Eigen::Vector2d pixel{0, 0};  // full-image OpenCV pixels
  bool hit = false;
  std::string model, part;
  Eigen::Vector3d world_mm{0, 0, 0}, model_mm{0, 0, 0};
};

// The live registration of a part in one camera (Track).
struct TrackStatus {
  std::string model;
  int frames = 0, lost_frames = 0;
  bool lost = false;
  std::string lost_reason;
  double e_av_px = 0.0;
  int iterations = 0;
  double ms = 0.0;  // the last registration's time on the worker
};

// A recorded session shown in the views, one saved frame at a time.
struct ReplayStatus {
  std::string folder;
  int frames = 0;   // frame records in the session
  int index = -1;   // the one shown
  std::string camera, procedure, stage;
  int step = -1;
  std::optional<double> bench_time_s;
  nlohmann::json last_estimate;  // the last estimate record before the frame (null if none)
};

struct WorkstationState {
  bool ready = false;  // the bench is open
  std::string error;   // why it could not be opened
  std::string bench_name, paper;
  bool simulated = false;
  std::vector<std::string> cameras, procedures;
  std::vector<AxisState> axes;
  std::optional<std::string> fault;  // latched in the motion layer
  std::optional<ProcedureStatus> procedure;
  std::string message;             // the last refusal or error of a command, for the status line
  std::uint64_t message_seq = 0;   // counts them
  std::uint64_t commands_queued = 0; // commands handed to the worker (a refusal at once counts too)
  std::uint64_t commands_done = 0;   // of them, carried out or refused: all settled when equal
  std::optional<double> bench_clock_s;
  std::string calibration_file;
  std::optional<ReplayStatus> replay;
  bool tracking = false;
  std::map<std::string, TrackStatus> track;  // by camera, while Track is on
  // The last click (first) and shift-click (second) measurements.
  std::optional<PointMeasurement> first_point, second_point;
  // The calibration wizard, while it is open (its camera is the only one grabbed then).
  std::optional<WizardStatus> wizard;
  // Step 2 of the wizard, paper 002's virtual camera, while it is open (its camera alone is grabbed).
  std::optional<VirtualWizardStatus> virtual_wizard;
  std::string calibration_target_model;  // the chessboard the wizard uses
  // Step 3 of the wizard: the last successful Jacobian calibration run, until it is saved.
  std::vector<std::string> jacobians_summary;  // empty: none to save
  std::string jacobians_saved;                 // where they went
};

struct LogLine {
  LogLevel level = LogLevel::kInfo;
  double t_s = 0.0;
  std::string text;
};

struct WorkstationOptions {
  WorkstationBenchOptions bench;
  std::filesystem::path out_dir;  // sessions go here; empty: procedures run without a session
  cv::Size default_view{640, 536};
  bool live = true;  // grab the cameras when no procedure runs
  int log_lines = 500;
  // The calibration wizard's chessboard (assets/models/chessboard.glb); the wizard saves into the
  // bench's calibration set, or out_dir/calibration.yml when it has none.
  std::filesystem::path calibration_target_model;
};

class Workstation {
 public:
  explicit Workstation(WorkstationOptions options);
  // Aborts a running procedure, stops every axis, joins the worker.
  ~Workstation();
  Workstation(const Workstation&) = delete;
  Workstation& operator=(const Workstation&) = delete;

  double now_s() const;  // the workstation clock
  WorkstationState state() const;
  CameraFeedState feed(const std::string& camera) const;
  std::vector<LogLine> log_lines() const;

  // Views and overlay.
  void set_view_window(const std::string& camera, const ViewWindow& window);
  void set_overlay_mode(OverlayMode mode);
  OverlayMode overlay_mode() const { return overlay_mode_; }
  void set_live(bool live) { live_ = live; }
  // Track: the registration servo on each new live frame of the cameras that see a tracked part
  // (WorkstationBench::tracked_parts); the overlay follows the registered pose, moved on by the
  // stages' nominal travel since. Off: the nominal pose again.
  void set_tracking(bool on);

  // Stage commands, carried out by the worker through the motion layer. A refusal (limits, a
  // latched fault, a running procedure) is logged and becomes state().message.
  void jog(const std::string& axis, double delta);  // mm or rad
  void go_to(const std::string& axis, double target);
  // Moves `stage`'s translation axes so that what `camera` sees moves by distance_mm along
  // direction_in_camera (x right, y down, z away from the camera): view_jog.h. All axes are
  // checked against their limits before any moves.
  void jog_in_view(const std::string& camera, const std::string& stage, const Eigen::Vector3d& direction_in_camera,
                   double distance_mm);
  // Ray-casts a pixel of a camera's full image into the overlay's scene; `second`: the
  // shift-clicked point whose distance to the first is shown.
  void measure(const std::string& camera, const Eigen::Vector2d& pixel, bool second);
  void stop_axes();
  // Stops every axis now (from this thread) and latches the fault until clear_fault().
  void emergency_stop(const std::string& reason);
  void clear_fault();

  // Procedures (by name, from state().procedures). Step mode: each move waits for accept/reject.
  void start_procedure(const std::string& name, bool step_mode);
  void set_step_mode(bool step_mode);
  void pause_procedure();
  void resume_procedure();
  // Stops motion at once and aborts; the session is closed consistently.
  void abort_procedure(const std::string& reason = "aborted by the operator");
  // Answers the pending move; an edit is checked against the axes' limits first (refused with the
  // reason otherwise). False when nothing was pending or the edit was refused.
  bool accept_move(const std::optional<AxisTargets>& edited = std::nullopt);
  bool reject_move(const std::string& reason);

  // Replay: opens a session folder recorded on this bench (refused while a procedure runs) and
  // shows its saved frames in their cameras' views, the overlay at the axis targets the session
  // had commanded by then; live grabbing pauses until close_replay().
  void open_replay(const std::filesystem::path& folder);
  void replay_step(int delta);  // to the next (+1) or an earlier (-1) frame
  void close_replay();

  // The calibration wizard, step 1 (intrinsics) for one pinhole camera: while it is open only
  // that camera is grabbed, and procedures are refused. Refusals and failures become
  // state().message (and state().wizard->error for a solve).
  // board: the operator's chessboard (none: the bench's, scaled to the camera).
  void open_wizard(const std::string& camera, const std::optional<calib::BoardSpec>& board = std::nullopt);
  void close_wizard();
  void wizard_place(int suggestion);  // simulated bench: hold the target at a suggested pose
  void wizard_auto(bool on);          // simulated bench: every suggested pose, each once captured
  void wizard_capture();              // keep the next frame's board (skips stillness, similarity)
  void wizard_drop(int view);
  void wizard_undo();
  void wizard_select(int view);
  void wizard_solve();
  void wizard_apply_advice(int index);
  void wizard_save();
  // The calibration wizard, step 2 (paper 002's virtual camera) for the eye-in-hand camera, once
  // its intrinsics are in the set; it closes step 1. While it is open only that camera is grabbed,
  // and procedures are refused. close_wizard() closes it too.
  void open_virtual_wizard(const std::string& camera);
  void virtual_find_pairs();
  void virtual_accept(int pair, bool on);
  void virtual_pick_edge(const Eigen::Vector2d& pixel);  // full-image px
  void virtual_make_pair(const Eigen::Vector2d& p, const Eigen::Vector2d& q);
  void virtual_solve();
  void virtual_save();
  // Writes the last successful Jacobian calibration run (paper 000) into the calibration set.
  void save_jacobians();

  // The scene the overlay draws now (tracked parts where they were registered); waits for the
  // worker (for tests and tools).
  Scene overlay_scene();

  // Runs `fn` on the worker with the bench (for tests and tools); waits for it. Throws what fn
  // throws, or loupe::Error when the bench is not open.
  void run_on_worker(const std::function<void(WorkstationBench&)>& fn);

 private:
  struct Feed;
  void worker_main();
  void open_bench();
  void drain_commands();
  void enqueue(std::function<void()> command, bool refused_during_procedure = false, const std::string& what = "");
  void refuse(const std::string& message);
  void step_procedure();
  void finish_procedure();
  void write_report(const std::filesystem::path& session_dir, const Procedure& procedure);
  void grab_next_camera();
  void publish_frame(const std::string& camera, const cv::Mat& image, std::uint64_t frame_id);
  // Re-makes the views whose window or overlay mode changed from the kept frames.
  void refresh_views();
  void republish(const std::string& camera);
  ViewImage make_view(const std::string& camera, const cv::Mat& image, const ViewWindow& window);
  void publish_axes();
  void publish_procedure();

  WorkstationOptions options_;
  const std::chrono::steady_clock::time_point start_;

  // Worker-only.
  std::unique_ptr<GlContext> context_;
  std::unique_ptr<Renderer> overlay_renderer_;
  std::unique_ptr<WorkstationBench> bench_;
  std::unique_ptr<Procedure> procedure_;
  std::unique_ptr<Session> session_;
  std::size_t next_camera_ = 0;
  double last_advance_s_ = 0.0;
  double last_axes_s_ = 0.0;
  std::map<std::string, cv::Mat> last_full_;  // per camera, the newest frame
  std::unique_ptr<tracking::RayCaster> ray_caster_;
  struct Replay;
  std::unique_ptr<Replay> replay_;
  std::unique_ptr<WorkstationWizard> wizard_;
  std::unique_ptr<VirtualCameraWizard> virtual_wizard_;
  void virtual_command(const std::string& what, std::function<void(VirtualCameraWizard&)> fn);
  // After a save: the camera's view shows it calibrated, through the new calibration.
  void show_calibration_of(const std::string& camera);
  // The camera a wizard step has open, or "".
  std::string wizard_camera() const;
  std::optional<JacobianCalibrationResult> last_jacobians_;
  // The calibration set the wizard saves into: the bench's, or out_dir/calibration.yml.
  std::filesystem::path calibration_set_file() const;
  void publish_wizard();
  void wizard_command(const std::string& what, std::function<void(WorkstationWizard&)> fn);
  void show_replay_frame(int index);
  std::optional<std::map<std::string, double>> shown_positions_;  // replay: the recorded targets
  // Track: per tracked model, the world-frame correction registered * nominal^-1, applied to it
  // and to the models on its stage.
  std::map<std::string, Eigen::Isometry3d> corrections_;
  Scene shown_scene() const;  // what the overlay draws and the clicks measure
  void track(const std::string& camera, const cv::Mat& image);
  std::optional<Eigen::Vector3d> coarse_translation(const Scene& scene, const std::string& camera,
                                                    const TrackedPart& part, const cv::Mat& image);
  std::atomic<bool> tracking_{false};  // the overlay's scene, built at the first click

  // Shared.
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> queue_;
  bool stop_ = false;
  WorkstationState state_;
  std::map<std::string, CameraFeedState> feeds_;
  std::map<std::string, ViewWindow> windows_;
  mutable std::mutex log_mutex_;  // log_ only (the logger calls in with its own lock held)
  std::deque<LogLine> log_;
  std::atomic<hw::MotionLayer*> motion_{nullptr};
  std::atomic<OverlayMode> overlay_mode_{OverlayMode::kShaded};
  std::atomic<bool> live_{true};
  std::atomic<bool> procedure_active_{false};
  std::atomic<bool> abort_requested_{false};
  std::atomic<bool> paused_{false};
  std::atomic<bool> replaying_{false};
  OperatorGate gate_;
  std::thread worker_;
};

}  // namespace loupe::assembly
