#include "assembly/calibration_target.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/units.h"
#include "hw/image_formation.h"
#include "render/model_io.h"

namespace loupe::assembly {
namespace {

constexpr int kSquaresX = 17, kSquaresY = 10;

// Board frame -> camera frame for a board facing the camera: the printed face (+Z of the model)
// towards the camera (-z of the camera), the board's x along the image's u.
Eigen::Matrix3d facing_camera() { return Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal(); }

// The board's mount: a white card behind the board, a square and a half wider on every side, the
// quiet zone a chessboard detector needs around the outer squares (black corner squares against a
// dark background would merge with it).
Part white_mount(const Model& board, double square_mm) {
  Part mount;
  mount.name = "mount";
  for (const Part& p : board.parts) {
    if (p.name == "white") mount.color = p.color;
  }
  const float s = static_cast<float>(square_mm);
  const float x0 = -1.5f * s, y0 = -1.5f * s, x1 = (kSquaresX + 1.5f) * s, y1 = (kSquaresY + 1.5f) * s;
  const float z = -0.55f * s;  // just behind the board's 0.5-square plate
  mount.positions = {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}};
  mount.normals.assign(4, Eigen::Vector3f::UnitZ());
  mount.indices = {0, 1, 2, 0, 2, 3};
  return mount;
}

}  // namespace

CalibrationTarget chessboard_target(const std::filesystem::path& chessboard_glb, double square_mm) {
  if (!(square_mm > 0.0) || !std::isfinite(square_mm)) {
    throw Error("calibration target: square_mm must be > 0, got " + std::to_string(square_mm));
  }
  ModelLoadOptions load;
  load.scale_to_mm = square_mm;  // the model's squares are 1 mm
  CalibrationTarget t;
  Model board = load_model(chessboard_glb, load);
  board.parts.push_back(white_mount(board, square_mm));
  t.model = std::make_shared<const Model>(std::move(board));
  t.spec.detector = calib::BoardDetector::kClassic;
  t.spec.size = cv::Size(kSquaresX - 1, kSquaresY - 1);
  t.spec.square_mm = square_mm;
  t.model_from_board = Eigen::Translation3d(square_mm, square_mm, 0.0);
  return t;
}

double chessboard_square_for(const Camera& camera, double distance_mm, double board_fraction) {
  if (!camera.is_pinhole()) throw Error("calibration target: camera '" + camera.name + "' is not a pinhole camera");
  if (!(distance_mm > 0.0)) throw Error("calibration target: the distance must be > 0");
  const double mm_per_px = distance_mm / camera.pinhole().fx;
  const double wanted = board_fraction * camera.width * mm_per_px / kSquaresX;
  // The catalogue value nearest on a log scale (1, 2, 2.5, 5 per decade).
  const double decade = std::pow(10.0, std::floor(std::log10(wanted)));
  double best = decade;
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    if (std::abs(std::log(m * decade / wanted)) < std::abs(std::log(best / wanted))) best = m * decade;
  }
  return best;
}

FocusRange camera_focus_range(const hw::BenchConfig& config, const Camera& nominal, double max_coc_px) {
  if (!nominal.is_pinhole()) throw Error("calibration target: camera '" + nominal.name + "' is not a pinhole camera");
  const hw::ImagingOptions options = hw::imaging_options_for(config, nominal.name);
  if (!options.focus_distance_mm) {
    throw Error(config.file.string() + ": camera '" + nominal.name +
                "': the wizard needs imaging.focus_distance_mm to place the calibration target");
  }
  FocusRange r;
  r.focus_mm = *options.focus_distance_mm;
  const hw::DefocusModel dof = hw::defocus_model(nominal, options, r.focus_mm);
  // CoC = aperture_times_f * |1/zf - 1/z|: the nearer side is the tighter one.
  const double k = max_coc_px / std::max(dof.aperture_times_f, 1e-12);
  const double z_near = 1.0 / (1.0 / r.focus_mm + k);
  r.half_depth_mm = r.focus_mm - z_near;
  return r;
}

std::vector<Eigen::Isometry3d> suggested_target_poses(const Camera& camera, const FocusRange& focus,
                                                      const CalibrationTarget& target,
                                                      const TargetPoseOptions& options) {
  if (!camera.is_pinhole()) throw Error("calibration target: camera '" + camera.name + "' is not a pinhole camera");
  if (options.views < 1) throw Error("calibration target: at least one view");
  const PinholeIntrinsics& k = camera.pinhole();
  const double d = focus.focus_mm;
  const double w_px = target.width_mm() * k.fx / d, h_px = target.height_mm() * k.fy / d;
  const double m = options.margin_px;
  if (w_px + 2 * m > camera.width || h_px + 2 * m > camera.height) {
    throw Error("calibration target: a board of " + std::to_string(target.width_mm()) + " x " +
                std::to_string(target.height_mm()) + " mm does not fit camera '" + camera.name + "' at " +
                std::to_string(d) + " mm");
  }
  // Tilts that keep the board's far edge within the depth of field.
  auto max_tilt = [&](double extent_mm) {
    const double s = std::min(1.0, focus.half_depth_mm / (0.5 * extent_mm));
    return std::min(deg_to_rad(options.max_tilt_deg), std::asin(s));
  };
  const double tilt_x = max_tilt(target.height_mm()), tilt_y = max_tilt(target.width_mm());
  const Eigen::Vector3d centre_in_model(0.5 * target.width_mm(), 0.5 * target.height_mm(), 0.0);
  const Eigen::Vector3d corners_in_model[4] = {{0, 0, 0},
                                               {target.width_mm(), 0, 0},
                                               {target.width_mm(), target.height_mm(), 0},
                                               {0, target.height_mm(), 0}};
  const Eigen::Isometry3d world_from_cam = camera.cam_from_world.inverse();

  std::vector<Eigen::Isometry3d> poses;
  const double grid[3] = {0.0, 0.5, 1.0};
  for (int v = 0; v < options.views; ++v) {
    // The 3 x 3 grid first, then the quarter points between its cells (far enough from every
    // grid view for the capture rule's distance).
    const double quarter[4][2] = {{0.25, 0.25}, {0.75, 0.75}, {0.75, 0.25}, {0.25, 0.75}};
    const double fu = v < 9 ? grid[v % 3] : quarter[(v - 9) % 4][0];
    const double fv = v < 9 ? grid[v / 3] : quarter[(v - 9) % 4][1];
    const double sign = ((v / 2) % 2 == 0) ? 1.0 : -1.0;
    const double ax = (v % 2 == 0) ? sign * tilt_x : 0.3 * sign * tilt_x;
    const double ay = (v % 2 == 1) ? sign * tilt_y : -0.3 * sign * tilt_y;
    // Never square to the pixel grid: the renderer samples colour at pixel centres, so a board edge
    // along a pixel row would snap to it (up to 0.4 px of corner error within cornerSubPix's window); a real board is never
    // that square either.
    const double az = deg_to_rad((v % 2 == 0 ? 1.0 : -1.0) * (12.0 + 6.0 * (v % 3)));
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(ax, Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(ay, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(az, Eigen::Vector3d::UnitZ()))
                                  .toRotationMatrix() *
                              facing_camera();
    double u = m + 0.5 * w_px + fu * (camera.width - 2 * m - w_px);
    double vv = m + 0.5 * h_px + fv * (camera.height - 2 * m - h_px);
    Eigen::Isometry3d cam_from_model = Eigen::Isometry3d::Identity();
    // Pulled towards the image centre until the tilted board's corners are inside the margin.
    for (int tries = 0; tries < 40; ++tries) {
      const Eigen::Vector3d p((u - k.cx) / k.fx * d, (vv - k.cy) / k.fy * d, d);
      cam_from_model.linear() = r;
      cam_from_model.translation() = p - r * centre_in_model;
      bool inside = true;
      for (const Eigen::Vector3d& c : corners_in_model) {
        const Eigen::Vector2d px = camera.project(world_from_cam * (cam_from_model * c));
        if (!px.allFinite() || px.x() < m || px.y() < m || px.x() > camera.width - 1 - m ||
            px.y() > camera.height - 1 - m) {
          inside = false;
        }
      }
      if (inside) break;
      u = k.cx + 0.9 * (u - k.cx);
      vv = k.cy + 0.9 * (vv - k.cy);
    }
    poses.push_back(cam_from_model);
  }
  return poses;
}

SimulatedTargetHolder::SimulatedTargetHolder(hw::SimulatedBench& bench, CalibrationTarget target)
    : bench_(bench), target_(std::move(target)) {
  if (!target_.model) throw Error("calibration target: no model");
}

SimulatedTargetHolder::~SimulatedTargetHolder() { remove(); }

void SimulatedTargetHolder::place(const std::string& camera, const Eigen::Isometry3d& cam_from_model) {
  const Camera truth = bench_.world().true_camera(camera);
  bench_.hold_target(target_.name, target_.model, truth.cam_from_world.inverse() * cam_from_model);
}

void SimulatedTargetHolder::remove() { bench_.release_target(); }

}  // namespace loupe::assembly
