#include "assembly/workstation_wizard.h"

#include <chrono>
#include <cstdio>
#include <fstream>

#include "core/error.h"
#include "core/json_reader.h"
#include "core/log.h"
#include "hw/simulated_bench.h"

namespace loupe::assembly {
namespace {

Camera nominal_camera(WorkstationBench& bench, const std::string& camera) {
  const Scene scene = bench.overlay_scene();
  if (!scene.has_camera(camera)) throw Error("calibration wizard: the bench has no camera '" + camera + "'");
  // As the overlay knows it: at the zoom lens's setting, through a calibration when there is one.
  Camera c = bench.overlay_camera(camera, scene).camera;
  if (!c.is_pinhole()) {
    throw Error("calibration wizard: camera '" + camera + "' is telecentric; Zhang's method is for pinhole cameras");
  }
  return c;
}

std::string max_rms(double max_px, double rms_px) {
  char text[96];
  std::snprintf(text, sizeof text, "max %.3f px, RMS %.3f px", max_px, rms_px);
  return text;
}

}  // namespace

WorkstationWizard::Setup WorkstationWizard::setup_for(WorkstationBench& bench, const std::string& camera,
                                                      const std::filesystem::path& target_model,
                                                      const std::optional<calib::BoardSpec>& board) {
  Setup s = board_calibration_setup(bench.config(), nominal_camera(bench, camera), target_model);
  if (board) {
    // The operator's board: its inner corners and square as typed. The simulated holder holds the
    // bench's chessboard at that square, so a wrong corner count is refused as on a real bench.
    board->check();
    if (board->detector == calib::BoardDetector::kCharuco) {
      throw Error("calibration wizard: ChArUco boards are not offered in the window yet (loupe calib intrinsics "
                  "--detector charuco reads them)");
    }
    s.target = chessboard_target(target_model, board->square_mm);
    s.options.board = *board;
    s.options.detection =
        wizard_detection_options(s.target.spec.square_mm * s.nominal.pinhole().fx / s.focus.focus_mm);
  }
  return s;
}

WorkstationWizard::WorkstationWizard(WorkstationBench& bench, const std::string& camera,
                                     const std::filesystem::path& target_model, const std::filesystem::path& set_file,
                                     const std::optional<calib::BoardSpec>& board)
    : WorkstationWizard(bench, camera, setup_for(bench, camera, target_model, board), set_file) {}

WorkstationWizard::WorkstationWizard(WorkstationBench& bench, const std::string& camera, Setup setup,
                                     const std::filesystem::path& set_file)
    : bench_(bench),
      set_file_(set_file),
      target_(setup.target),
      suggestions_(suggested_target_poses(setup.nominal, setup.focus, setup.target)),
      wizard_(camera, cv::Size(setup.nominal.width, setup.nominal.height), setup.options) {
  if (auto* sim = dynamic_cast<hw::SimulatedBench*>(&bench_.bench())) {
    holder_ = std::make_unique<SimulatedTargetHolder>(*sim, *target_);
  }
  shown_.camera = camera;
  shown_.image_size = wizard_.image_size();
  char text[128];
  std::snprintf(text, sizeof text, "%d x %d chessboard (inner corners; squares %.3g mm)",
                setup.options.board.size.width, setup.options.board.size.height, setup.options.board.square_mm);
  shown_.board = text;
  shown_.can_place = holder_ != nullptr;
  shown_.suggestions = static_cast<int>(suggestions_.size());
  shown_.set_file = set_file_.string();
  shown_.decision = holder_ ? "place the target (Place, or Auto for every suggested pose)"
                            : "hold the " + shown_.board + " in view, still, at the focus";
  // An unfinished calibration of this camera resumes; one that cannot be read is set aside.
  const std::filesystem::path views = views_file();
  if (std::filesystem::exists(views)) {
    try {
      std::ifstream in(views);
      wizard_.restore(nlohmann::json::parse(in), views.string());
      shown_.decision = "resumed " + std::to_string(wizard_.views().size()) + " views kept before (" + views.string() + ")";
      LOUPE_LOG(kInfo, "calibration wizard: " << camera << ": " << shown_.decision);
    } catch (const std::exception& e) {
      const std::filesystem::path aside = views.string() + ".unreadable";
      std::error_code ec;
      std::filesystem::rename(views, aside, ec);
      shown_.error = std::string("the views kept before could not be resumed (moved to ") + aside.string() + "): " + e.what();
      LOUPE_LOG(kWarn, "calibration wizard: " << shown_.error);
    }
  }
}

std::filesystem::path WorkstationWizard::views_file() const {
  return set_file_.parent_path() / "wizard" / (wizard_.camera() + "_views.json");
}

void WorkstationWizard::keep_views() {
  try {
    std::filesystem::create_directories(views_file().parent_path());
    write_file_atomically(views_file(), wizard_.views_json().dump(1));
  } catch (const std::exception& e) {
    shown_.error = std::string("the kept views could not be written: ") + e.what();
    LOUPE_LOG(kWarn, "calibration wizard: " << shown_.error);
  }
}

WorkstationWizard::~WorkstationWizard() {
  if (pending_.valid()) pending_.wait();
}

void WorkstationWizard::on_frame(const hw::Frame& frame) {
  const bool force = force_next_;
  force_next_ = false;
  const WizardFrame f = wizard_.feed(frame, force);
  ++shown_.frames;
  shown_.corners = f.detection.found ? f.detection.image_points : std::vector<cv::Point2f>{};
  shown_.refusal = f.captured ? "" : calib::to_string(f.decision.refusal);
  shown_.decision = f.decision.message;
  if (f.captured) {
    LOUPE_LOG(kInfo, "calibration wizard: " << wizard_.camera() << ": " << f.decision.message);
    keep_views();
    if (auto_ && holder_) advance_auto("");
  } else if (auto_ && holder_ && f.decision.refusal != calib::CaptureRefusal::kMoving &&
             ++lasting_refusals_ >= kAutoSkipAfterRefusals) {
    // A pose this camera cannot use (too like a kept one, past the border, ...) stops nothing:
    // Auto says why and goes on, as an operator would.
    const std::string note = "pose " + std::to_string(suggestion_ + 1) + " skipped (" + f.decision.message + ")";
    LOUPE_LOG(kInfo, "calibration wizard: " << wizard_.camera() << ": " << note);
    advance_auto(note);
  }
}

void WorkstationWizard::advance_auto(const std::string& note) {
  if (!note.empty()) skipped_.push_back(note);
  if (suggestion_ + 1 < static_cast<int>(suggestions_.size())) {
    place(suggestion_ + 1);
    if (!note.empty()) shown_.decision = note;
    return;
  }
  auto_ = false;
  holder_->remove();
  shown_.decision += skipped_.empty() ? " - every suggested pose captured"
                                      : " - every suggested pose shown, " + std::to_string(skipped_.size()) + " skipped";
}

void WorkstationWizard::poll() {
  if (pending_.valid() && pending_.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
    try {
      solved_ = pending_.get();
      shown_.error.clear();
      LOUPE_LOG(kInfo, "calibration wizard: " << wizard_.camera() << ": " << solved_->quality.reason);
    } catch (const std::exception& e) {
      solved_.reset();
      shown_.error = e.what();
      LOUPE_LOG(kWarn, "calibration wizard: " << e.what());
    }
  }
}

WizardStatus WorkstationWizard::status() const {
  WizardStatus s = shown_;
  s.suggestion = suggestion_;
  s.auto_place = auto_;
  s.coverage = wizard_.coverage();
  s.heat_map = wizard_.heat_map();
  s.solving = pending_.valid();
  for (std::size_t i = 0; i < wizard_.views().size(); ++i) {
    WizardViewShown v;
    v.name = wizard_.views()[i].name;
    v.params = wizard_.views()[i].params;
    if (solved_ && solved_->run.views.size() == wizard_.views().size() &&
        i < solved_->run.calibration.per_view_rms_px.size()) {
      v.rms_px = solved_->run.calibration.per_view_rms_px[i];
    }
    s.views.push_back(v);
  }
  if (solved_) {
    WizardSolveShown w;
    const auto& q = solved_->quality;
    const auto& c = solved_->run.calibration;
    w.ready = q.ready;
    w.reason = q.reason;
    for (const auto& cr : q.criteria) w.criteria.push_back(cr.describe());
    for (const auto& a : solved_->advice) w.advice.emplace_back(a.change, a.reason);
    w.options = solved_->run.options.describe_flags();
    w.fx = c.camera_matrix(0, 0);
    w.fy = c.camera_matrix(1, 1);
    w.cx = c.camera_matrix(0, 2);
    w.cy = c.camera_matrix(1, 2);
    w.sd_fx = c.std_deviations.fx;
    w.sd_fy = c.std_deviations.fy;
    w.sd_cx = c.std_deviations.cx;
    w.sd_cy = c.std_deviations.cy;
    w.distortion = c.distortion;
    w.sd_distortion = c.std_deviations.distortion;
    w.rms_px = c.rms_px;
    if (solved_->run.hold_out) {
      w.hold_out = std::string("halves differ by ") +
                   max_rms(solved_->run.hold_out->covered_max_px, solved_->run.hold_out->covered_rms_px) +
                   " over the covered part";
    } else {
      w.hold_out = "hold-out check skipped: " + solved_->run.hold_out_skipped;
    }
    for (std::size_t v = 0; v < c.residuals.size() && v < solved_->run.views.size(); ++v) {
      std::vector<std::pair<cv::Point2f, cv::Point2f>> r;
      for (std::size_t k = 0; k < c.residuals[v].size() && k < solved_->run.views[v].image_points.size(); ++k) {
        r.emplace_back(solved_->run.views[v].image_points[k], c.residuals[v][k]);
      }
      w.residuals.push_back(std::move(r));
    }
    s.solve = std::move(w);
  }
  return s;
}

void WorkstationWizard::place(int suggestion) {
  if (!holder_) throw Error("calibration wizard: a hardware bench: hold the board in view yourself");
  if (suggestion < 0 || suggestion >= static_cast<int>(suggestions_.size())) {
    throw Error("calibration wizard: no suggested pose " + std::to_string(suggestion + 1) + " (there are " +
                std::to_string(suggestions_.size()) + ")");
  }
  holder_->place(wizard_.camera(), suggestions_[static_cast<std::size_t>(suggestion)]);
  suggestion_ = suggestion;
  lasting_refusals_ = 0;
}

void WorkstationWizard::set_auto(bool on) {
  if (on && !holder_) throw Error("calibration wizard: Auto needs the simulated bench's target holder");
  auto_ = on;
  if (on) {
    skipped_.clear();
    place(suggestion_ + 1 < static_cast<int>(suggestions_.size()) ? suggestion_ + 1 : 0);
  }
}

void WorkstationWizard::drop(std::size_t index) {
  wizard_.drop(index);
  keep_views();
  solved_.reset();
  shown_.selected_view = -1;
}

void WorkstationWizard::undo() {
  if (!wizard_.undo()) throw Error("calibration wizard: nothing to undo");
  keep_views();
  solved_.reset();
}

void WorkstationWizard::select_view(int index) { shown_.selected_view = index; }

void WorkstationWizard::solve() {
  if (pending_.valid()) throw Error("calibration wizard: a solve is already running");
  if (wizard_.views().size() < 3) {
    throw Error("calibration wizard: " + std::to_string(wizard_.views().size()) +
                " views kept; Zhang's method needs at least 3");
  }
  // A copy of the wizard solves on a thread of its own: the live feed and captures go on.
  pending_ = std::async(std::launch::async, [copy = wizard_] { return copy.solve(); });
  shown_.error.clear();
}

void WorkstationWizard::apply_advice(std::size_t index) {
  if (!solved_ || index >= solved_->advice.size()) throw Error("calibration wizard: no such advice");
  wizard_.set_solve_options(solved_->advice[index].options);
  solve();
}

std::vector<std::filesystem::path> WorkstationWizard::save() {
  if (!solved_) throw Error("calibration wizard: not saved: solve first");
  if (solved_->run.views.size() != wizard_.views().size()) {
    throw Error("calibration wizard: not saved: the views changed since the solve; solve again");
  }
  const auto files = save_intrinsics(*solved_, wizard_.camera(), bench_.config().name, set_file_);
  shown_.saved = files.front().string();
  std::error_code ec;
  std::filesystem::remove(views_file(), ec);  // finished: nothing to resume
  bench_.load_calibration(set_file_);
  LOUPE_LOG(kInfo, "calibration wizard: " << wizard_.camera() << ": saved into " << set_file_.string());
  return files;
}

}  // namespace loupe::assembly
