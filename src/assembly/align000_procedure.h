#pragma once
// Paper 000's alignment procedure (§IV, Fig. 10) as a step-able state machine on a bench:
//   measure B (C1: L_br, L_pr, L_qr; C2, C3: B's side lines) -> move B out of view -> refocus C1 on
//   A -> measure A (C1: groove lines L_ar, region R; C2, C3: A's side lines L_ia4, L_ia5) -> move B
//   back, refocus C1 on B -> coarse orientation (eqs 7-8, inv(J1), PI) until below the threshold
//   about each axis -> fine orientation (eqs 9-12, steps of epsilon about Z) -> A's feature lines
//   (eqs 13-14, V_i'; or, with coaxial_feature_lines, B's silhouettes as the parts' models put them
//   coaxially, found in the expected image) -> position (eq 15, pinv(J3), PI on the manipulator's
//   X, Y) until below the threshold -> insert about 10 % of B's length, along A's axis as C2 and
//   C3 see it (the paper inserts along the manipulator's Z; its A is vertical on the rotation
//   platform).
//
// One difference from the paper, forced by the bench: paper 000's platform turns A, so its
// orientation loop re-measures A while B stays away. assets/benches/paper000.json's platform
// carries B (on the manipulator), so every orientation cycle must see B: A is measured once
// (it never moves) and B is brought back before the orientation loop instead of after it.
// Whichever part the platform carries, the errors are "B minus A" and the platform command's sign
// follows from which part it carries (tracking/coarse_orientation.h).
//
// One step() = one control cycle: command, settle on the bench's clock (Bench::settle, which the
// simulated bench runs instantly on the wall clock), grab, measure. Where the images of one cycle
// serve the next stage as well (the cycle that finds the coarse error below the threshold is also
// fine orientation's first look, and so on), the stages follow each other within the cycle.
//
// The bench file knows the cameras' poses only roughly (tens of pixels at 2.3 um/px): the first
// look locates B in each camera (prediction_shift.h), and every search of B after it uses the
// nominal predictions shifted by that camera's shift; A's first look adds A's own (small) shift.
//
// Safety: every motion goes through the bench's motion layer. A refused motion, a latched fault
// (contact, emergency stop), an axis that did not reach its target within its time (a stalled
// stage), a lost frame, a missing feature or a stage that does not converge within its cycle
// budget fails the procedure with the reason; on_stop() then stops every axis. Everything is
// logged to the session (ProcedureLog): stages, commands, measurements, estimates (with the
// truth on the simulated bench, alignment_truth.h).
#include <Eigen/Core>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "assembly/alignment_truth.h"
#include "assembly/expected_image.h"
#include "assembly/paper000_features.h"
#include "assembly/prediction_shift.h"
#include "assembly/pi_controller.h"
#include "assembly/procedure.h"
#include "assembly/session.h"
#include "core/units.h"
#include "hw/bench.h"
#include "hw/bench_config.h"
#include "tracking/pose_estimation_000.h"

namespace loupe::calib {
struct CalibrationSet;
}
namespace loupe::hw {
class SimulatedBench;
}

namespace loupe::assembly {

struct JacobianCalibrationResult;

// What the procedure needs from the calibration set: J1 (rad/rad), J2, J3 (px/mm), V2', V3'.
struct Align000Calibration {
  std::optional<Eigen::Matrix3d> j1;
  std::optional<Eigen::Matrix<double, 2, 3>> j2;
  std::optional<Eigen::Matrix<double, 4, 3>> j3;
  std::optional<Eigen::Vector2d> v2_prime, v3_prime;

  // From a calibration set (its "jacobians" entry; zero matrices count as missing).
  static Align000Calibration from_set(const calib::CalibrationSet& set);
  // From a Jacobian calibration run's result.
  static Align000Calibration from_run(const JacobianCalibrationResult& result);
  // What is missing ("J1", "V2'", ...); empty when complete.
  std::vector<std::string> missing() const;
};

struct Align000Options {
  // Paper 000 §V.C.
  PiGains orientation_gains{0.18, 0.55};  // Kp1, Ki1
  PiGains position_gains{0.25, 0.65};     // Kp3, Ki3
  double coarse_threshold_rad = deg_to_rad(0.1);  // about each axis
  double fine_epsilon_rad = deg_to_rad(0.03);
  double position_threshold_mm = 0.002;           // along X and Y
  // Coarse orientation in C1 by the median of the levers' angle differences instead of eq (7)'s
  // mean (tracking/coarse_orientation.h).
  bool coarse_c1_median = false;
  // C1's focus drive moves C1 along its optical axis only as far as the drive is aligned with it:
  // 0.1 deg off moves C1 8 um sideways over the 4.5 mm refocus from B to A, which A's C1 lines
  // would carry into the groove points and the position. Before B moves out, C1's image of B is
  // measured with the drive focus_probe_mm either side of B's focus (focus_probe_frames frames
  // each, median lines) and the image shift per mm of drive travel fitted from B's C1 lines; A's
  // C1 lines and region are then moved back by it. 0: off (the paper's procedure).
  double focus_probe_mm = 0.4;
  int focus_probe_frames = 3;
  // The targets of eq (15) from B's own lever corners about B's centre in C1, put on A's axis in
  // each side camera (tracking/coaxial_feature_lines_000.h), instead of eqs (13)-(14)'s groove
  // points: those lie the clearance out from B's corners (2.5 um of bias in X on paper 000's
  // parts) and eq (14) carries 0.5-1 mm through J3i J2^+. false: the paper's eqs (13)-(14).
  bool coaxial_feature_lines = false;
  // Fine orientation tests B's corners at the levers' width as made (B's model, in C1's scale of
  // A's grooves), about the middle of each lever's corners as found (tracking::corners_at_width):
  // C1 finds the levers' side edges 1-2 px wide each, which put corners of two levers into R at
  // once on benches as made. false: the corners as found (the paper's).
  bool fine_corners_at_model_width = false;
  // Frames measured per control cycle, each line their median (line_median.h): one frame's
  // lines scatter by about 0.05 deg and half a pixel, which a deadbeat controller chases.
  int frames_per_cycle = 1;
  // Cycle budgets: a stage that has not converged by then fails the procedure.
  int max_coarse_cycles = 25;
  int max_fine_cycles = 20;
  int max_position_cycles = 25;
  // Insertion: this fraction of B's length beyond A's top (paper: about 10 % of 30 mm).
  double insertion_fraction = 0.10;
  // B goes in along A's axis as the side cameras see it; a larger apparent tilt than this stops
  // the procedure instead (something is wrong with A or with the measurement).
  double max_insertion_tilt_deg = 1.0;
  // B goes down in steps of insertion_step_mm; before each the side cameras measure B's lateral
  // error on what of its levers stands above A's top face (from insertion_visible_margin_mm above
  // it, at least insertion_min_visible_mm of lever), and a larger error than
  // insertion_tolerance_mm is taken out with the step. At the depth it is measured once more and
  // logged. insertion_extra_cycles bounds the cycles beyond the steps down.
  double insertion_step_mm = 1.0;
  double insertion_tolerance_mm = 0.0015;
  double insertion_visible_margin_mm = 0.15;
  double insertion_min_visible_mm = 0.6;
  int insertion_extra_cycles = 4;
  // Frames per insertion cycle (C2 and C3 only; each line their median, as frames_per_cycle).
  int insertion_frames = 1;
  double b_length_mm = 30.0;
  // Manipulator travel that takes B out of the three views (X, Y; each within the max step).
  Eigen::Vector2d out_of_view_mm{5.0, 5.0};
  // A move must end within (distance / speed) * time_factor + time_margin_s of bench time, with
  // the encoder within target_tolerance_steps steps of the target; otherwise the stage stalled.
  double move_time_factor = 1.5;
  double move_time_margin_s = 0.5;
  double target_tolerance_steps = 1.5;
  // Fine orientation's sign: the platform turns B about +Z by -sign * dtheta_c1 (eq 12 gives
  // +eps when a P corner lies in R: P is the counter-clockwise corner, so B must turn clockwise).
  double fine_sign = 1.0;
  Paper000Geometry geometry;
  FeatureMeasureOptions features;
  ShiftSearchOptions shift_search;        // the first look at each camera (prediction_shift.h)
  tracking::FineOrientationOptions fine;  // epsilon_rad is replaced by fine_epsilon_rad
  // Keep camera images (with the measured lines drawn) before alignment, after orientation and
  // after position alignment, for reports (as paper 000 Fig. 14).
  bool keep_snapshots = true;
  int snapshot_width_px = 816;
  // Save those frames into the session as well.
  bool save_snapshot_frames = true;

  // The paper's gains and thresholds (the defaults above).
  static Align000Options paper();
  // A deadbeat controller (Kp 0, Ki 1: each cycle moves by the whole estimated error, the
  // calibrated Jacobians being the model) on the median of 3 frames per cycle, with thresholds
  // at what the measurement and the stages resolve (orientation 0.03 deg; manipulator: 1 um),
  // C1's median over the levers, the corners at the levers' width and the coaxial feature lines.
  static Align000Options fast();
  // Throws loupe::Error naming the bad option.
  void check() const;
};

struct Align000Snapshot {
  std::string camera;
  std::string moment;  // "before alignment", "after orientation", "after position"
  cv::Mat image;       // BGR, the measured lines drawn
};

// Control cycles (step() calls) each stage took part in, and the totals.
struct Align000Counts {
  int coarse = 0, fine = 0, position = 0;
  int control_steps = 0;  // distinct cycles of the servo stages (coarse to position)
  int fine_rotations = 0;
  int insertion = 0;      // insertion cycles (measure, correct, step down), not counted above
};

class Align000Procedure : public Procedure {
 public:
  // `bench` and `config` must outlive the procedure; `session` may be null. The calibration is
  // checked at the first step: without it the procedure refuses to start (fails saying what is
  // missing). Throws loupe::Error for bad options or a bench without a rotation platform and a
  // manipulator of three axes, a focus drive for the top camera, or the geometry's cameras.
  Align000Procedure(hw::Bench& bench, const hw::BenchConfig& config, const Align000Calibration& calibration,
                    Session* session = nullptr, Align000Options options = {});

  std::string name() const override { return "align000"; }
  // Fig. 10's stages as this procedure enters them.
  std::vector<std::string> checklist() const override {
    return {"check calibration", "measure B", "focus drive's image shift", "move B out of view", "refocus C1 on A",
            "measure A", "move B back, refocus C1 on B", "coarse orientation", "fine orientation",
            "A's feature lines", "position", "insert"};
  }

  // The image a camera's optics would form of a believed scene (expected_image.h): with it, the
  // coaxial feature lines place B's silhouettes where the extraction finds them in the expected
  // image of B coaxial with A, not where the geometry puts them (the defocus moves some by
  // pixels). Without it (the default), the geometry's.
  void set_expected_image(ExpectedImage expected_image) { expected_image_ = std::move(expected_image); }

  const Align000Counts& counts() const { return counts_; }
  // The true alignment error (simulated bench only) at the end of position alignment, i.e.
  // before the insertion; nullopt elsewhere or before that.
  const std::optional<AlignmentError>& final_truth() const { return final_truth_; }
  // The true error now (simulated bench only).
  std::optional<AlignmentError> truth_now() const;
  // The last estimates (deg about the platform's axes; um along the manipulator's X, Y).
  const Eigen::Vector3d& last_orientation_error_rad() const { return last_rotation_; }
  const Eigen::Vector2d& last_position_error_mm() const { return last_translation_; }
  const std::vector<Align000Snapshot>& snapshots() const { return snapshots_; }
  // What the estimates were made from, for diagnostics against the truth: A's lines (measured
  // once, B out of view), B's shift per camera, and the feature lines L_is1, L_is2 of C2 and C3
  // with the rows eq (15) compares at.
  using Lines = std::map<std::string, tracking::ExtractedLine>;
  const Lines& a_lines() const { return a_lines_; }
  const std::map<std::string, Eigen::Vector2d>& shifts() const { return shifts_; }
  const tracking::FeatureLines& feature_lines_c2() const { return lines_c2_; }
  const tracking::FeatureLines& feature_lines_c3() const { return lines_c3_; }
  double v_ref_c2() const { return v_ref_c2_; }
  double v_ref_c3() const { return v_ref_c3_; }

 protected:
  void do_step() override;
  void on_stop() override;
  void on_transition(const std::string& what) override { log_.transition(what); }

 private:
  enum class Phase { kMeasureB, kFocusShift, kMoveOut, kRefocusA, kMeasureA, kMoveBack, kServo, kInsert, kDone };
  enum class Servo { kCoarse, kFine, kFeatureLines, kPosition };
  struct Images {
    std::map<std::string, cv::Mat> by_camera;
  };

  void check_calibration();
  Images grab_all();
  Images grab(const std::vector<std::string>& cameras);  // one frame of each; throws for an empty one
  // Finds each camera's prediction shift (prediction_shift.h) from `part`'s lines at its first
  // look, on top of the shifts already in `shifts` (B's are the camera's; A's add its own small
  // deviation from the nominal scene to them).
  void locate(const Images& images, const std::vector<PredictedLine>& predicted, const std::string& part,
              std::map<std::string, Eigen::Vector2d>& shifts);
  // Searches the predictions, shifted by `shifts` (per camera).
  Lines measure(const Images& images, const std::vector<PredictedLine>& predicted, const std::string& what,
                const std::map<std::string, Eigen::Vector2d>& shifts);
  Scene nominal_now() const;
  std::map<std::string, double> travel() const;
  // Moves the axes to absolute targets, settles, and checks they got there; throws (failing the
  // procedure) when not.
  void move_axes(const std::vector<std::pair<std::string, double>>& targets, const std::string& why);
  void snapshot(const Images& images, const Lines& lines, const std::string& moment);
  void log_estimate(const std::string& what, const nlohmann::json& errors, nlohmann::json extra = {});
  std::optional<nlohmann::json> truth_json() const;

  void measure_b();
  void measure_focus_shift();
  void move_out();
  void refocus_a();
  void measure_a();
  void move_back();
  void servo_cycle();
  bool coarse(const Lines& b);
  bool fine(const Lines& b);
  void feature_lines(const Lines& b);
  bool position(const Lines& b, const Images& images);
  void insert();
  // Eq (15) in C2 and C3 from B's side lines against A's feature lines, then pinv(J3).
  tracking::PositionError position_error_of(const Lines& b) const;
  void start_insertion();
  // B's lateral error (manipulator X, Y; mm) from the side cameras during the insertion.
  Eigen::Vector2d insertion_lateral_error();

  // The levers (1-based) whose three C1 lines were all found; throws when fewer than at_least.
  std::vector<int> complete_levers(const Lines& b, int at_least) const;
  std::vector<tracking::LeverLines> levers(const Lines& b, const std::vector<int>& which) const;
  std::vector<Line2d> grooves(const std::vector<int>& which) const;
  // A's centre in C1 (px) and the distance of its groove lines from it (px): the point equidistant
  // from the three lines, which are chords at one radius.
  Eigen::Vector3d a_centre_and_groove_distance() const;
  double groove_radius_mm() const;  // from A's model
  const Line2d& line(const Lines& lines, const std::string& name) const;

  hw::Bench& bench_;
  const hw::BenchConfig& config_;
  Align000Calibration calibration_;
  Align000Options options_;
  ProcedureLog log_;
  const hw::SimulatedBench* simulated_ = nullptr;  // when the bench is the simulated one (truth)
  ExpectedImage expected_image_;

  std::vector<std::string> platform_axes_, manipulator_axes_;
  std::string focus_axis_;
  std::map<std::string, double> initial_;       // every axis's initial position
  std::map<std::string, double> max_speed_, resolution_;
  std::string cam1_, cam2_, cam3_;
  std::string rz_axis_;           // the platform axis nearest Z_w
  double rz_sign_ = 1.0;          // its direction's sign along Z_w
  double platform_sign_ = -1.0;   // -1: the platform carries B (moves by -error); +1: it carries A
  double manipulator_sign_ = -1.0;
  double v_ref_c2_ = 0.0, v_ref_c3_ = 0.0;  // rows where B's tip meets A's top (side cameras)

  Phase phase_ = Phase::kMeasureB;
  Servo servo_ = Servo::kCoarse;
  std::map<std::string, Eigen::Vector2d> shifts_;    // B's per camera (px), from locate()
  std::map<std::string, Eigen::Vector2d> a_shifts_;  // A's
  Lines a_lines_;                           // A's lines (C1 grooves, side lines), measured once
  cv::Mat region_;                          // R: A's region in C1 (Otsu)
  Eigen::Vector2d out_from_{0, 0};          // manipulator X, Y before moving out
  double focus_b_ = 0.0;                    // f1 target with C1 on B's levers
  Eigen::Vector2d focus_shift_px_per_mm_ = Eigen::Vector2d::Zero();  // C1's image shift per mm of f1
  std::unique_ptr<PiController> orientation_pi_, position_pi_;
  Eigen::Vector3d rotation_start_ = Eigen::Vector3d::Zero();
  Eigen::Vector2d translation_start_ = Eigen::Vector2d::Zero();
  tracking::FineOrientation last_fine_;
  std::vector<int> fine_levers_;
  tracking::FeatureLines lines_c2_, lines_c3_;
  Eigen::Vector3d last_rotation_ = Eigen::Vector3d::Zero();
  Eigen::Vector2d last_translation_ = Eigen::Vector2d::Zero();
  struct Insertion {
    Eigen::Vector3d direction = Eigen::Vector3d::Zero();  // manipulator X, Y, Z per mm down
    double gap_mm = 0.0;    // B's tip above A's top when the insertion began
    double depth_mm = 0.0;  // travel down: the gap and the insertion
    double done_mm = 0.0;   // travel commanded so far
    int max_cycles = 0;
  };
  std::optional<Insertion> insertion_;
  std::optional<AlignmentError> final_truth_;
  Align000Counts counts_;
  std::vector<Align000Snapshot> snapshots_;
  bool snap_after_orientation_ = false;
};

}  // namespace loupe::assembly
