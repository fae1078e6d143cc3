#pragma once
// Paper 002's AR-assisted peg-in-hole (§II.B, §V, §VI) as a step-able state machine on a bench:
//   phase 1, grip (eye-to-hand CCD-1 and CCD-2): open the jaws, check that both fixed cameras see
//     the micropeg between them, close the jaws on it;
//   phase 2, transport: the carrier (gripper, peg and CCD-3) to the approach position;
//   phase 3, eye-in-hand CCD-3:
//     intrinsics (Zhang, from board views: calib/intrinsics_calibration.h),
//     step-wise virtual calibration (eqs 9-12) from the block's edges and the rod's silhouettes
//       found in the CCD-3 image near where the nominal camera puts them; the pose used is then
//       refined with Zhang's intrinsics held and a prior of the mounting tolerance (the block's
//       nearly flat front lets focal length trade against distance: see calibrate_virtual()),
//     the registration servo (eqs 16-19) tracking the rod (the block is carried with it) with the
//       paper's degrees of freedom (the rod along X_w and Z_w),
//     the tip: from the triangular plate marker (§V.A) when use_marker is set and CCD-3 sees it,
//       else from the peg's own tip in the image (the default: see use_marker); plus the peg's
//       place in the jaws measured in phase 1,
//     align X (the carrier's X axis) then Z (the assembly stage's Z axis), each closed-loop:
//       move, grab, register, measure again until the error is below the tolerance;
//     to the hole's entrance (entrance_gap_mm before it, along Y), then align X and Z again
//       there, with the tip held where the approach frames put it in CCD-3's frame;
//     align Z in the side camera CCD-2 (side_camera_z): the peg's lit silhouette against the
//       rod's, which CCD-3's 45-degree view cannot tell from a depth error;
//     go/no-go: the predicted lateral error (the remaining estimated error plus k sigma of the
//       registration and the tip) against the radial clearance (paper: 20 um on the diameter);
//     insert along Y (the carrier's Y axis).
// One step() = one stage or one control cycle; every motion goes through the motion layer.
//
// Safety: a refused motion, a latched fault (a contact of peg and rod, an emergency stop), an axis
// that does not reach its target in time (stalled), a lost frame, a missing feature, a lost
// registration, a stage that does not converge within its cycle budget or a no-go fail the
// procedure with the reason; on_stop() then stops every axis. Everything is logged to the session
// (ProcedureLog), with the truth beside each estimate on the simulated bench.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "assembly/procedure.h"
#include "assembly/session.h"
#include "calib/intrinsics_calibration.h"
#include "calib/virtual_calibration.h"
#include "hw/bench.h"
#include "hw/bench_config.h"
#include "render/scene.h"
#include "tracking/line_extractor.h"
#include "tracking/marker_detection.h"
#include "tracking/marker_points.h"
#include "tracking/registration_scene.h"

namespace loupe::hw {
class SimulatedBench;
}

namespace loupe::assembly {

// CCD-3's intrinsics as the procedure gets them: views of a chessboard (Zhang's method runs in the
// procedure's intrinsics stage) or intrinsics calibrated before (a calibration file).
struct Peg002Calibration {
  std::vector<calib::CalibrationView> board_views;
  std::optional<PinholeIntrinsics> intrinsics;
  calib::IntrinsicsCalibrationOptions intrinsics_options;
  // What is missing; empty when the procedure can start.
  std::vector<std::string> missing() const;
};

struct Peg002Options {
  std::string ccd1 = "CCD-1", ccd2 = "CCD-2", ccd3 = "CCD-3";
  std::string rod = "rod", block = "block", gripper = "gripper", peg = "peg";
  // Phase 1: the jaws' opening to receive the peg, and to hold it (the peg's diameter).
  double jaw_open_mm = 0.2;
  double jaw_grip_mm = 0.08;
  // Mean grey-level difference between the peg's axis and its surroundings that shows the peg is
  // there, in CCD-1 and CCD-2. Phase 1 also measures where the peg sits in the jaws (across each
  // fixed camera's view); correct_grip applies that to the tip phase 3 aligns.
  double min_peg_contrast = 6.0;
  bool correct_grip = true;
  // How far (px) from the nominal prediction the fixed cameras' features are searched (their
  // poses are uncalibrated here: 0.1 deg is 15 px at 100 mm).
  double grip_search_px = 60.0;
  // Phase 2: absolute targets of the carrier's axes at the approach position (missing axes: their
  // initial position, where the bench's scene has the approach pose).
  std::map<std::string, double> approach_mm;
  // Virtual calibration: how far (px) from its prediction an edge is searched (the nominal pose
  // of CCD-3 is off by up to 0.2 deg: 70 px at 3 um/px) and the shortest usable edge.
  double edge_max_offset_px = 80.0;
  double min_edge_length_px = 120.0;
  // rms of eq (9)'s h over the pairs: the block's edges are soft (out of focus), and pieces of them
  // (the rod and the gripper hide parts) leave a few px; the registration then works relative to
  // the camera, where most of a pose error cancels between hole and tip.
  double max_calibration_residual_px = 5.0;
  // The edges are found along profiles across the prediction in the image smoothed by
  // edge_blur_px (the block, out of focus, spreads its 7-11 grey-level steps over 20-30 px):
  // the steepest change, at least min_edge_step grey levels over 2 px.
  double edge_blur_px = 2.0;
  double min_edge_step = 0.6;
  calib::VirtualCalibrationOptions virtual_calibration;
  // Use the camera pose refined with Zhang's intrinsics held (true) rather than the step-wise
  // result's pose and focal lengths (see calibrate_virtual() for why).
  bool hold_intrinsics = true;
  // CCD-3's mounting tolerance about its nominal pose (the prior of that refinement).
  double camera_rotation_sigma_deg = 0.1;
  double camera_position_sigma_mm = 0.02;
  // Registration: the rod's degrees of freedom (world tx, ty, tz, rx, ry, rz; paper eq 15: the
  // rod along Z_w with the camera along X_w: tx and tz) and the largest e_av (eq 19) accepted.
  tracking::SceneRegistrationOptions registration = default_registration();
  double max_registration_error_px = 2.0;
  // The marker: its detection, its plate's datums and the tip geometry (delta, r); and how far (px)
  // from the prediction the peg's tip is searched where the marker is not in view.
  tracking::MarkerDetectionOptions marker;
  tracking::MarkerPointsOptions marker_points = default_marker_points();
  double marker_search_px = 60.0;
  // Take the tip from the marker where CCD-3 sees it (else, and with this off, from the peg's own
  // tip in the image). Off by default: on this bench the plate's wings leave CCD-3's frame at
  // 3-4 um/px, and at 5 um/px its blurred, half-hidden sides moved the tip by 10-30 um from frame
  // to frame (measured 2026-12-17), where the peg's sharp silhouette gives a few um.
  bool use_marker = false;
  // Alignment: the estimated error (per axis) below which an axis is aligned, and cycle budgets.
  double align_tolerance_mm = 0.002;
  int max_align_cycles = 10;
  // Go/no-go: insertion goes ahead when |remaining error (x, z)| + sigma_factor * sigma stays
  // within the radial clearance (hole_diameter - peg_diameter) / 2. sigma combines the
  // registration's covariance of the hole centre and the marker's corner noise (marker_sigma_px,
  // at CCD-3's scale at the tip).
  double hole_diameter_mm = 0.100;
  double peg_diameter_mm = 0.080;
  double rod_diameter_mm = 2.0;  // the mating rod's outside (its silhouettes in the side camera)
  double sigma_factor = 2.0;
  double marker_sigma_px = 0.25;
  // Insertion: how deep the peg's tip goes into the hole (the hole is 1.5 mm deep; the jaws end
  // 0.8 mm behind the tip).
  double insertion_depth_mm = 0.5;
  // Before inserting, the carrier takes the tip to this gap before the hole's entrance (along Y,
  // as estimated), where X and Z are aligned once more: the carrier's Y axis is not exactly
  // parallel to the hole (0.1 deg drifts 3.4 um over the 1.9 mm from the approach position, and
  // contacts at the entrance came from that). 0: insert from the approach position.
  double entrance_gap_mm = 0.2;
  // At the entrance, after CCD-3's X and Z alignment there, Z is aligned again in the side camera
  // CCD-2 (assembly/coaxial_offset.h): the peg's lit top silhouette against the rod's, each fitted
  // as a blurred step with a ramp inside, less their radii. CCD-3 alone trades depth against
  // height (the rod's and the tip's Y are only assumed, and a Y error became a Z error of the same
  // size: contacts up to 21 um off). The go/no-go then takes Z from that measurement. On 36
  // benches as made: inserted 33 where CCD-3 alone inserted 22 (docs/procedure-peg002.md). Off:
  // CCD-3 alone, as paper 002 does.
  bool side_camera_z = true;
  // How far (px) across its prediction the side camera's rod and peg axes are searched (CCD-2 is
  // uncalibrated: 0.1 deg of its mounting is 15 px at 100 mm).
  double side_search_px = 60.0;
  // CCD-2 frames per measurement: their median is the estimate, their spread part of its sigma.
  int side_frames = 3;
  // A move must end within (distance / speed) * time_factor + time_margin_s of bench time, with
  // the encoder within target_tolerance_steps steps of the target; otherwise the axis stalled.
  double move_time_factor = 1.5;
  double move_time_margin_s = 0.5;
  double target_tolerance_steps = 1.5;
  // Save every frame grabbed (phase 1: CCD-1, CCD-2; phase 3: CCD-3) into the session.
  bool save_frames = true;

  static tracking::SceneRegistrationOptions default_registration();
  static tracking::MarkerPointsOptions default_marker_points();
  // Throws loupe::Error naming the bad option.
  void check() const;
};

// The true state of peg and hole (simulated bench only): where the peg's tip is relative to the
// hole (the rod's hole frame: +Y along the hole axis, into the rod).
struct Peg002TruthError {
  Eigen::Vector3d tip_in_hole_mm = Eigen::Vector3d::Zero();
  double lateral_mm() const { return std::hypot(tip_in_hole_mm.x(), tip_in_hole_mm.z()); }
  double depth_mm() const { return tip_in_hole_mm.y(); }  // negative: before the entrance
};
// Throws loupe::Error naming a model or datum the scene has not got.
Peg002TruthError peg002_truth_error(const Scene& true_scene, const std::string& rod = "rod",
                                    const std::string& peg = "peg");

// Cycles (step() calls) the stages took, and what was measured.
struct Peg002Counts {
  int align_x = 0, align_z = 0;
  int registrations = 0;  // CCD-3 frames registered
  int calibration_pairs = 0;
  int side_z = 0;  // cycles of the Z alignment in the side camera (side_frames CCD-2 frames each)
};

class Peg002Procedure : public Procedure {
 public:
  // `bench` and `config` must outlive the procedure; `session` may be null. The calibration is
  // checked at the first step: without CCD-3's intrinsics the procedure refuses to start (fails
  // saying what is missing). Throws loupe::Error for bad options or a bench without a carrier of
  // three translation axes (X, Y, Z), an object stage with a Z axis carrying the rod, a gripper
  // axis, or the cameras and models named in the options.
  Peg002Procedure(hw::Bench& bench, const hw::BenchConfig& config, Peg002Calibration calibration,
                  Session* session = nullptr, Peg002Options options = {});

  std::string name() const override { return "peg002"; }
  // Section II.B's stages as this procedure enters them.
  std::vector<std::string> checklist() const override {
    std::vector<std::string> stages = {"grip (eye-to-hand CCD-1, CCD-2)", "transport to the approach position",
                                       "intrinsics (Zhang)", "virtual calibration (step-wise, eqs 9-12)", "align X", "align Z",
                                       "to the hole's entrance"};
    if (options_.side_camera_z) stages.push_back("align Z in the side camera (CCD-2)");
    stages.insert(stages.end(), {"go/no-go", "insert along Y"});
    return stages;
  }

  const Peg002Counts& counts() const { return counts_; }
  // The truth at the moment of insertion (after the go), or when the procedure stopped in phase 3.
  const std::optional<Peg002TruthError>& final_truth() const { return final_truth_; }
  std::optional<Peg002TruthError> truth_now() const;
  // Registration error against the truth (simulated bench only): mean distance (px) between where
  // the calibrated camera puts the registered rod's and block's feature points and where the true
  // camera images the true ones. At the last registration; nullopt before.
  const std::optional<double>& registration_error_px() const { return registration_error_px_; }
  // The last estimates (world, mm): hole centre, peg tip; their difference (hole - tip).
  const Eigen::Vector3d& hole_estimate() const { return hole_; }
  const Eigen::Vector3d& tip_estimate() const { return tip_; }
  // The predicted lateral error of the go/no-go (mm); nullopt before it.
  const std::optional<double>& predicted_lateral_mm() const { return predicted_lateral_mm_; }
  // side_camera_z, simulated bench only: the last CCD-2 measurement of hole minus tip along Z
  // minus the truth at that moment (mm); nullopt before it.
  const std::optional<double>& side_z_truth_error_mm() const { return side_z_truth_error_mm_; }
  const std::optional<calib::VirtualCalibrationResult>& virtual_calibration() const { return virtual_; }
  const std::optional<calib::IntrinsicsCalibration>& intrinsics_calibration() const { return zhang_; }
  double last_e_av_px() const { return last_e_av_px_; }

 protected:
  void do_step() override;
  void on_stop() override;
  void on_transition(const std::string& what) override { log_.transition(what); }

 private:
  enum class Phase { kGrip, kTransport, kIntrinsics, kVirtualCalibration, kAlignX, kAlignZ, kToEntrance, kSideZ, kGoNoGo, kInsert, kDone };

  // Stages.
  void grip();
  void transport();
  void intrinsics();
  void calibrate_virtual();
  bool align(int axis_index);  // 0: X, 2: Z; true when aligned
  void to_entrance();
  bool align_z_in_side_camera();  // true when aligned
  void go_no_go();
  void insert();

  // Measurement of one CCD-3 frame: registration of the rod, the marker, hole and tip.
  void measure(const std::string& what);
  cv::Mat grab(const std::string& camera);
  // The tip (world) in a CCD-3 frame: from the marker where it is used and found, else from the
  // peg's silhouette; `info` gets what was measured.
  Eigen::Vector3d measure_tip(const cv::Mat& image, const Scene& scene, const Camera& cam, nlohmann::json& info);
  // The peg's tip (world) from its silhouette in a CCD-3 image; `info` gets what was measured.
  Eigen::Vector3d peg_tip_from_image(const cv::Mat& image, const Scene& scene, const Camera& cam,
                                     const Eigen::Vector3d& grip, nlohmann::json& info) const;
  // Carrier and object-stage displacement (world, mm) since the initial positions, from the
  // encoders, along the axes' nominal directions.
  Eigen::Vector3d carrier_displacement() const;
  Eigen::Vector3d object_displacement() const;
  // The scene loupe believes in now: nominal parts moved by the stages, the rod and block at the
  // last registered pose, CCD-3 as calibrated (moved with the carrier).
  Scene believed_scene() const;
  Camera ccd3_now() const;
  // Phase 1: the peg's place in the jaws across the camera's view (CCD-1: X, CCD-2: Z), the
  // peg's centreline at its tip against the gripper sleeve's axis extrapolated to the tip.
  void measure_grip(const std::string& camera, const cv::Mat& image);
  void move_axes(const std::vector<std::pair<std::string, double>>& targets, const std::string& why);
  void log_estimate(const std::string& what, const nlohmann::json& errors, nlohmann::json extra = {});
  std::optional<nlohmann::json> truth_json() const;
  std::optional<double> registration_truth_px() const;

  hw::Bench& bench_;
  const hw::BenchConfig& config_;
  Peg002Calibration calibration_;
  Peg002Options options_;
  ProcedureLog log_;
  const hw::SimulatedBench* simulated_ = nullptr;

  std::array<std::string, 3> carrier_axes_;           // along X, Y, Z
  std::array<Eigen::Vector3d, 3> carrier_direction_;  // nominal directions
  std::string object_z_axis_, jaws_axis_;
  Eigen::Vector3d object_z_direction_ = Eigen::Vector3d::UnitZ();
  std::map<std::string, double> initial_, max_speed_, resolution_;

  Phase phase_ = Phase::kGrip;
  PinholeIntrinsics intrinsics_;
  std::optional<calib::IntrinsicsCalibration> zhang_;
  std::optional<calib::VirtualCalibrationResult> virtual_;
  Eigen::Isometry3d ccd3_from_world_calibrated_ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d carrier_at_calibration_ = Eigen::Vector3d::Zero();
  bool rod_registered_ = false;
  Eigen::Isometry3d world_from_rod_ = Eigen::Isometry3d::Identity();  // registered
  Eigen::Vector3d object_at_registration_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d hole_covariance_ = Eigen::Matrix3d::Zero();
  double tip_mm_per_px_ = 0.0;
  Eigen::Vector3d hole_ = Eigen::Vector3d::Zero(), tip_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d grip_offset_mm_ = Eigen::Vector3d::Zero();  // peg tip minus nominal, from phase 1
  double last_e_av_px_ = 0.0;
  std::optional<double> predicted_lateral_mm_;
  std::optional<double> registration_error_px_;
  std::optional<Peg002TruthError> final_truth_;
  Peg002Counts counts_;
  bool at_entrance_ = false;
  std::vector<Eigen::Vector3d> tips_in_ccd3_;  // the tip measured at the approach position, CCD-3's frame
  std::optional<double> side_z_error_mm_;  // hole minus tip along Z, CCD-2's last measurement
  double side_z_sigma_mm_ = 0.0;
  std::optional<double> side_z_truth_error_mm_;
  std::array<int, 2> pass_start_{0, 0};  // align X, align Z cycles before this pass (budget per pass)
};

}  // namespace loupe::assembly
