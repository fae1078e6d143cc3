#include "assembly/virtual_camera_wizard.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "assembly/calibration_set_update.h"
#include "assembly/peg002_procedure.h"
#include "core/error.h"
#include "core/line2d.h"
#include "core/log.h"
#include "core/units.h"
#include "hw/simulated_bench.h"
#include "tracking/profile_edge_search.h"

namespace loupe::assembly {
namespace {

std::string psi_text(const calib::VirtualPsi& p) {
  char text[256];
  std::snprintf(text, sizeof text,
                "E (%.3f, %.3f, %.3f) mm, alpha %.4f deg, beta %.4f deg, gamma %.4f deg, alpha_x %.1f px, "
                "alpha_y %.1f px, s %.2f px",
                p.eye.x(), p.eye.y(), p.eye.z(), rad_to_deg(p.alpha), rad_to_deg(p.beta), rad_to_deg(p.gamma), p.alpha_x,
                p.alpha_y, p.s);
  return text;
}

// Distance from x to the segment a-b.
double segment_distance(const Eigen::Vector2d& x, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = b - a;
  const double t = d.squaredNorm() > 0 ? std::clamp((x - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
  return (a + t * d - x).norm();
}

double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// The points whose overlay the operator relies on: paper 002 §VI.A(2)'s feature points (the
// rod's two horizontal edge points, the block's front corners) and the hole centre.
const std::vector<std::pair<const char*, const char*>>& check_datums() {
  static const std::vector<std::pair<const char*, const char*>> d = {
      {"rod", "hole_centre"}, {"rod", "edge_point_1"}, {"rod", "edge_point_2"}, {"block", "corner_1"},
      {"block", "corner_2"},  {"block", "corner_5"},   {"block", "corner_6"}};
  return d;
}

bool inside(const Camera& c, const Eigen::Vector2d& p) {
  return p.allFinite() && p.x() >= 0 && p.y() >= 0 && p.x() < c.width && p.y() < c.height;
}

}  // namespace

void VirtualCameraWizardOptions::check() const {
  search.check();
  calibration.check();
  if (!(snap_px > 0)) throw Error("virtual camera wizard: snap_px must be > 0");
  if (!(rotation_sigma_deg > 0) || !(position_sigma_mm > 0)) throw Error("virtual camera wizard: the prior's sigmas must be > 0");
  if (!(flag_sigmas > 0)) throw Error("virtual camera wizard: flag_sigmas must be > 0");
  if (!(max_residual_px > 0)) throw Error("virtual camera wizard: max_residual_px must be > 0");
}

Eigen::Isometry3d cam_from_world_at_initial(const Eigen::Isometry3d& calibrated_now, const Eigen::Isometry3d& nominal_now,
                                            const Eigen::Isometry3d& nominal_initial) {
  // The carrier's motion in the world, D = nominal_now^-1 * nominal_initial (world_from_cam_now =
  // D * world_from_cam_initial), moves the calibrated camera alike: C_now = C_initial * D^-1.
  return calibrated_now * nominal_now.inverse() * nominal_initial;
}

VirtualCameraWizard::VirtualCameraWizard(WorkstationBench& bench, const std::string& camera,
                                         const std::filesystem::path& set_file, VirtualCameraWizardOptions options)
    : bench_(bench), camera_(camera), set_file_(set_file), options_(std::move(options)) {
  options_.check();
  const Scene scene = bench_.overlay_scene();
  if (!scene.has_camera(camera_)) throw Error("virtual camera: the bench has no camera '" + camera_ + "'");
  // Paper 002's virtual camera is the eye-in-hand one, calibrated on the block's and the rod's edges.
  if (bench_.paper_procedure() != "peg002" || camera_ != Peg002Options{}.ccd3 || !scene.has_model("block") ||
      !scene.has_model("rod")) {
    throw Error("virtual camera: the bench has no model edges for " + camera_ +
                " (paper 002's virtual camera is its eye-in-hand camera, " + Peg002Options{}.ccd3 + ")");
  }
  const auto& set = bench_.calibration();
  const calib::CameraCalibration* entry = nullptr;
  if (set) {
    for (const auto& c : set->cameras) {
      if (c.name == camera_) entry = &c;
    }
  }
  if (!entry || !entry->intrinsics) {
    throw Error("virtual camera: " + camera_ + " has no intrinsics in the calibration set yet (step 1 first)");
  }
  zhang_ = entry->intrinsics->intrinsics;
  shown_.camera = camera_;
  shown_.set_file = set_file_.string();
  shown_.start = bench_.overlay_camera(camera_).note;
  shown_.message = "waiting for a frame of " + camera_;
  // The model's edges through the start camera, before any frame.
  const Camera start = start_camera();
  for (const ModelEdge& e : edges_now(start)) {
    Pair p;
    p.candidate.edge = e;
    const auto stretch = edge_in_view(start, e, options_.search.margin_px);
    p.candidate.in_view = stretch && ((*stretch)[1] - (*stretch)[0]).norm() >= options_.search.min_edge_length_px;
    if (stretch) p.candidate.predicted = *stretch;
    p.accepted = false;
    pairs_.push_back(p);
  }
  show_pairs();
}

Camera VirtualCameraWizard::start_camera() const {
  // Zhang's intrinsics at the nominal pose, or the virtual camera saved before (its K and pose),
  // moved with the stages as the overlay draws it.
  return bench_.overlay_camera(camera_).camera;
}

std::vector<ModelEdge> VirtualCameraWizard::edges_now(const Camera& start) const {
  Scene scene = bench_.overlay_scene();
  for (Camera& c : scene.cameras) {
    if (c.name == camera_) c = start;  // the rod's silhouettes as seen from the start camera's centre
  }
  return peg002_model_edges(scene, camera_);
}

void VirtualCameraWizard::on_frame(const cv::Mat& grey) {
  if (grey.empty() || grey.type() != CV_8UC1) return;
  frame_ = grey;
  if (!shown_.have_frame) shown_.message = "press Find pairs";
  shown_.have_frame = true;
}

void VirtualCameraWizard::find_pairs() {
  if (frame_.empty()) throw Error("find pairs: no frame of " + camera_ + " yet");
  const Camera start = start_camera();
  const std::vector<EdgePairCandidate> found = find_edge_pairs(frame_, start, edges_now(start), options_.search);
  std::vector<Pair> next;
  for (std::size_t i = 0; i < found.size(); ++i) {
    if (i < pairs_.size() && pairs_[i].manual) {
      next.push_back(pairs_[i]);  // a pair made by hand stays
      continue;
    }
    next.push_back({found[i], found[i].found.has_value(), false});
  }
  pairs_ = std::move(next);
  picked_ = -1;
  int n = 0;
  for (const auto& p : pairs_) n += p.candidate.found ? 1 : 0;
  shown_.message = std::to_string(n) + " of " + std::to_string(pairs_.size()) + " model edges found in the frame";
  shown_.error.clear();
  LOUPE_LOG(kInfo, "virtual camera wizard: " << camera_ << ": " << shown_.message);
  show_pairs();
}

void VirtualCameraWizard::set_accepted(std::size_t pair, bool on) {
  if (pair >= pairs_.size()) throw Error("virtual camera: there is no pair " + std::to_string(pair));
  if (on && !pairs_[pair].candidate.found) {
    throw Error("virtual camera: " + pairs_[pair].candidate.edge.name + " has no image edge (make one: click the edge, then drag)");
  }
  pairs_[pair].accepted = on;
  show_pairs();
}

bool VirtualCameraWizard::pick_edge(const Eigen::Vector2d& pixel) {
  int best = -1;
  double best_d = 15.0;
  for (std::size_t i = 0; i < pairs_.size(); ++i) {
    const auto& c = pairs_[i].candidate;
    if (!c.in_view) continue;
    const double d = segment_distance(pixel, c.predicted[0], c.predicted[1]);
    if (d < best_d) {
      best_d = d;
      best = static_cast<int>(i);
    }
  }
  picked_ = best;
  shown_.message = best < 0 ? "no model edge within 15 px of the click"
                            : "picked " + pairs_[static_cast<std::size_t>(best)].candidate.edge.name +
                                  ": drag along its edge in the image";
  show_pairs();
  return best >= 0;
}

void VirtualCameraWizard::make_pair(const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
  if (picked_ < 0) throw Error("make a pair: click a model edge first");
  if (frame_.empty()) throw Error("make a pair: no frame of " + camera_ + " yet");
  if ((q - p).norm() < 20.0) throw Error("make a pair: drag at least 20 px along the edge");
  // As the automatic search does: the fine scale, then the coarse one for a faint, wide edge.
  const auto& o = options_.search;
  std::string why;
  auto seg = tracking::search_profile_edge(tracking::smoothed_for_edge_search(frame_, o.edge_blur_px), p, q, options_.snap_px,
                                           o.min_edge_step, why);
  if (!seg && o.coarse_half_baseline_px > 0) {
    std::string coarse_why;
    seg = tracking::search_profile_edge(tracking::smoothed_for_edge_search(frame_, o.coarse_blur_px), p, q, options_.snap_px,
                                        o.min_edge_step, coarse_why, o.coarse_half_baseline_px);
    if (!seg) why += "; coarse: " + coarse_why;
  }
  Pair& pair = pairs_[static_cast<std::size_t>(picked_)];
  if (!seg) {
    throw Error("make a pair: no edge within " + std::to_string(static_cast<int>(options_.snap_px)) + " px of the drag (" +
                why + ")");
  }
  pair.candidate.found = *seg;
  pair.candidate.why.clear();
  pair.candidate.offset_px = Line2d::through_points(pair.candidate.predicted[0], pair.candidate.predicted[1])
                                 .signed_distance(0.5 * ((*seg)[0] + (*seg)[1]));
  pair.manual = true;
  pair.accepted = true;
  shown_.message = "paired " + pair.candidate.edge.name + " by hand";
  picked_ = -1;
  show_pairs();
}

void VirtualCameraWizard::solve() {
  calib::LinePairSet set;
  for (const auto& p : pairs_) {
    if (p.accepted && p.candidate.found) set.pairs.push_back({*p.candidate.found, p.candidate.edge.world});
  }
  const int parameters = static_cast<int>(calib::all_psi_parameters(options_.calibration).size());
  VirtualSolveShown s;
  s.parameters = parameters;
  stepwise_.reset();
  held_.reset();
  calibrated_.reset();
  saved_h_.clear();
  shown_.solve.reset();  // a failed solve leaves nothing to save
  // Each line fixes two parameters at most, and paper 002's solver needs 4 pairs.
  const int min_lines = std::max(static_cast<int>(options_.calibration.limits.min_pairs), (parameters + 1) / 2);
  const int n = static_cast<int>(set.pairs.size());
  if (n < min_lines) {
    s.rank_note = std::to_string(min_lines - n) + " more lines needed (Psi has " + std::to_string(parameters) +
                  " parameters, a line fixes 2 at most; " + std::to_string(n) + " accepted)";
    s.reason = "not calibrated: " + s.rank_note;
    shown_.solve = s;
    shown_.message = s.reason;
    show_pairs();
    return;
  }
  const Camera start = start_camera();
  nominal_at_solve_ = bench_.overlay_scene().camera(camera_).cam_from_world;
  stepwise_ = calib::calibrate_virtual_camera(set, zhang_, calib::psi_from_pinhole(start.pinhole(), start.cam_from_world),
                                              options_.calibration);
  for (const auto& st : stepwise_->stages) {
    s.stages.push_back({st.name, st.iterations, st.rms_before_px, st.rms_after_px, psi_text(st.psi_after)});
  }
  s.stepwise_rms_px = stepwise_->residual_px;
  {
    std::string sig;
    for (std::size_t i = 0; i < stepwise_->covariance_parameters.size(); ++i) {
      char item[64];
      std::snprintf(item, sizeof item, "%s%s %.3g", i ? ", " : "", stepwise_->covariance_parameters[i].c_str(),
                    std::sqrt(std::max(0.0, stepwise_->covariance(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i)))));
      sig += item;
    }
    s.sigmas = sig;
  }
  s.rank = stepwise_->covariance_rank;
  if (s.rank < parameters) {
    s.rank_note = "the pairs do not fix Psi (rank " + std::to_string(s.rank) + " of " + std::to_string(parameters) + "): " +
                  std::to_string((parameters - s.rank + 1) / 2) + " more lines needed, in directions the accepted ones lack";
  }
  Camera calibrated = start;
  calibrated.intrinsics = stepwise_->intrinsics;
  calibrated.cam_from_world = stepwise_->cam_from_world;
  calibrated_ = calibrated;
  // For comparison: the pose alone, Zhang's intrinsics held, the mounting tolerance as its prior.
  held_ = calib::refine_pose_from_lines(set, zhang_, start.cam_from_world, deg_to_rad(options_.rotation_sigma_deg),
                                        options_.position_sigma_mm);
  s.held_rms_px = held_->rms_px;
  Camera held = start;
  held.intrinsics = zhang_;
  held.cam_from_world = held_->cam_from_world;
  {
    const Eigen::Vector3d moved = held.cam_from_world.inverse().translation() - start.cam_from_world.inverse().translation();
    const double turned = Eigen::AngleAxisd(held.cam_from_world.linear() * start.cam_from_world.linear().transpose()).angle();
    char text[200];
    std::snprintf(text, sizeof text,
                  "the pose alone with Zhang's intrinsics held (for comparison): h %.2f px, eye moved (%.1f, %.1f, "
                  "%.1f) um and turned %.4f deg from the start",
                  held_->rms_px, 1000 * moved.x(), 1000 * moved.y(), 1000 * moved.z(), rad_to_deg(turned));
    s.held = text;
  }
  // The feature points through both solutions, and (simulated bench) against the truth.
  const Scene nominal = bench_.overlay_scene();
  const auto* sim = dynamic_cast<const hw::SimulatedBench*>(&bench_.bench());
  std::optional<Scene> truth;
  std::optional<Camera> true_cam;
  if (sim) {
    truth = sim->world().true_scene();
    true_cam = sim->world().true_camera(camera_);
  }
  double apart = 0, sb = 0, ss = 0, sh = 0;
  int n_apart = 0;
  for (const auto& [model, datum] : check_datums()) {
    if (!nominal.has_model(model) || !nominal.model(model).model->find_datum(datum)) continue;
    const SceneModel& nm = nominal.model(model);
    const Eigen::Vector3d x = nm.world_from_model * nm.model->datum(datum).point;
    const Eigen::Vector2d ps = calibrated.project(x), ph = held.project(x);
    if (inside(calibrated, ps)) {
      apart += (ps - ph).norm();
      ++n_apart;
    }
    if (!truth || !truth->has_model(model)) continue;
    const SceneModel& tm = truth->model(model);
    const Eigen::Vector2d t = true_cam->project(tm.world_from_model * tm.model->datum(datum).point);
    if (!inside(*true_cam, t)) continue;
    VirtualCheckPoint c;
    c.name = std::string(model) + " " + datum;
    c.before_px = (start.project(x) - t).norm();
    c.stepwise_px = (ps - t).norm();
    c.held_px = (ph - t).norm();
    sb += c.before_px;
    ss += c.stepwise_px;
    sh += c.held_px;
    s.check_points.push_back(c);
  }
  if (n_apart > 0) s.solutions_apart_px = apart / n_apart;
  s.focal_change = std::max(std::abs(stepwise_->psi.alpha_x / zhang_.fx - 1.0), std::abs(stepwise_->psi.alpha_y / zhang_.fy - 1.0));
  s.saves_held = s.focal_change > options_.max_focal_change;
  {
    char text[200];
    std::snprintf(text, sizeof text,
                  s.saves_held ? "saves the pose with Zhang's intrinsics held: the step-wise focal lengths are %.1f %% off "
                                 "Zhang's (more than %.1f %%), traded against the distance"
                               : "saves the step-wise result: its focal lengths are within %.1f %% of Zhang's (limit %.1f %%)",
                  100 * s.focal_change, 100 * options_.max_focal_change);
    s.choice = text;
  }
  for (auto& c : s.check_points) c.saved_px = s.saves_held ? c.held_px : c.stepwise_px;
  if (!s.check_points.empty()) {
    const double k = static_cast<double>(s.check_points.size());
    s.check_before_px = sb / k;
    s.check_stepwise_px = ss / k;
    s.check_held_px = sh / k;
    s.check_saved_px = s.saves_held ? sh / k : ss / k;
  }
  if (s.saves_held) calibrated_ = held;
  // Flags, on the one saved: a robust sigma of h (the median's), not below the endpoints' noise.
  saved_h_ = s.saves_held ? held_->h_px : stepwise_->h_px;
  std::vector<double> abs_h;
  for (const auto& h : saved_h_) {
    abs_h.push_back(std::abs(h[0]));
    abs_h.push_back(std::abs(h[1]));
  }
  s.sigma_px = std::max(1.4826 * median_of(abs_h), options_.calibration.endpoint_sigma_px);
  const double saved_rms = s.saves_held ? held_->rms_px : stepwise_->residual_px;
  s.ready = s.rank_note.empty() && saved_rms <= options_.max_residual_px;
  char text[200];
  if (!s.rank_note.empty()) {
    s.reason = "not ready: " + s.rank_note;
  } else if (!s.ready) {
    std::snprintf(text, sizeof text, "not ready: residual %.2f px exceeds %.2f px (drop the flagged pairs)", saved_rms,
                  options_.max_residual_px);
    s.reason = text;
  } else {
    std::snprintf(text, sizeof text, "ready: %d pairs, step-wise residual %.2f px (held %.2f px), the two %.2f px apart at "
                  "the feature points",
                  n, stepwise_->residual_px, held_->rms_px, s.solutions_apart_px);
    s.reason = text;
  }
  shown_.solve = s;
  shown_.message = s.reason;
  shown_.error.clear();
  LOUPE_LOG(kInfo, "virtual camera wizard: " << camera_ << ": " << s.reason
                                             << "; " << s.choice
                                             << (s.check_saved_px ? ", check points " + std::to_string(*s.check_saved_px) +
                                                                       " px from the truth"
                                                                 : std::string()));
  show_pairs();
}

void VirtualCameraWizard::show_pairs() {
  shown_.pairs.clear();
  shown_.accepted = 0;
  shown_.picked_edge = picked_;
  // The solve's residuals belong to the accepted pairs in order.
  std::size_t k = 0;
  for (const auto& p : pairs_) {
    VirtualPairShown v;
    v.edge = p.candidate.edge.name;
    v.in_view = p.candidate.in_view;
    v.found = p.candidate.found.has_value();
    v.accepted = p.accepted && v.found;
    v.manual = p.manual;
    v.predicted = p.candidate.predicted;
    if (v.found) v.image = *p.candidate.found;
    v.why = p.candidate.why;
    v.offset_px = p.candidate.offset_px;
    if (calibrated_) {
      if (const auto a = edge_in_view(*calibrated_, p.candidate.edge, 0.0)) v.after = *a;
    }
    if (v.accepted) {
      ++shown_.accepted;
      if (k < saved_h_.size() && shown_.solve) {
        const auto& h = saved_h_[k];
        v.residual_px = std::sqrt(0.5 * (h[0] * h[0] + h[1] * h[1]));
        v.flagged = *v.residual_px > options_.flag_sigmas * shown_.solve->sigma_px;
      }
      ++k;
    }
    shown_.pairs.push_back(v);
  }
}

void VirtualCameraWizard::save() {
  if (!shown_.solve || !shown_.solve->ready || !stepwise_) {
    throw Error("not saved: " + (shown_.solve ? shown_.solve->reason : std::string("calibrate first")));
  }
  // At the stages' initial positions: the nominal camera then and at the solve.
  const Eigen::Isometry3d nominal_initial = bench_.overlay_scene_at({}).camera(camera_).cam_from_world;
  const Eigen::Isometry3d nominal_now = nominal_at_solve_;
  if (!nominal_now.isApprox(bench_.overlay_scene().camera(camera_).cam_from_world, 1e-9)) {
    throw Error("not saved: the stages moved since the calibration (calibrate again)");
  }
  const bool held = shown_.solve->saves_held && held_;
  const PinholeIntrinsics k = held ? zhang_ : stepwise_->intrinsics;
  calib::VirtualCameraEntry entry;
  entry.cam_from_world =
      cam_from_world_at_initial(held ? held_->cam_from_world : stepwise_->cam_from_world, nominal_now, nominal_initial);
  entry.K = k.K();
  entry.psi = calib::psi_from_pinhole(k, entry.cam_from_world);
  entry.u0_px = k.cx;
  entry.v0_px = k.cy;
  entry.residual_px = held ? held_->rms_px : stepwise_->residual_px;
  try {
    update_calibration_set(set_file_, bench_.config().name,
                           [&](calib::CalibrationSet& set) { set.camera_or_add(camera_).virtual_camera = entry; });
  } catch (const Error& e) {
    shown_.error = std::string("the virtual camera was ") + e.what();
    throw Error(shown_.error);
  }
  bench_.load_calibration(set_file_);
  shown_.saved = set_file_.string();
  shown_.start = bench_.overlay_camera(camera_).note;
  shown_.message = "saved the virtual camera of " + camera_ + " into " + shown_.saved;
  LOUPE_LOG(kInfo, "virtual camera wizard: " << shown_.message);
}

}  // namespace loupe::assembly
