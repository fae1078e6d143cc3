// The registration servo (paper 002, eqs 16-19): see registration_servo.h.
#include "tracking/registration_servo.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"

namespace loupe::tracking {
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

double robust_weight(RobustLoss loss, double r, double scale) {
  switch (loss) {
    case RobustLoss::kNone:
      return 1.0;
    case RobustLoss::kHuber: {
      const double k = 1.345 * scale;
      return r <= k ? 1.0 : k / r;
    }
    case RobustLoss::kTukey: {
      const double c = 4.685 * scale;
      if (r >= c) return 0.0;
      const double q = 1.0 - (r / c) * (r / c);
      return q * q;
    }
  }
  return 1.0;
}

// One evaluation of all modalities at a pose: rows, per-feature magnitudes and weights.
struct Evaluation {
  std::vector<FeatureRow> rows;
  std::vector<int> row_modality;
  struct Feature {
    int modality = 0;
    int local = 0;
    double magnitude = 0.0;
    double base_weight = 0.0;
    double weight = 0.0;
  };
  std::vector<Feature> features;
  int usable = 0, inliers = 0;
  double e_av = 0.0;
};

Evaluation evaluate(const std::vector<RegistrationModality*>& modalities, const LinearizationPoint& at,
                    const RegistrationOptions& o) {
  Evaluation ev;
  std::vector<FeatureRow> local;
  for (std::size_t m = 0; m < modalities.size(); ++m) {
    local.clear();
    modalities[m]->linearize(at, local);
    int max_local = -1;
    for (const FeatureRow& r : local) max_local = std::max(max_local, r.feature);
    const int offset = static_cast<int>(ev.features.size());
    ev.features.resize(ev.features.size() + static_cast<std::size_t>(max_local + 1));
    for (int i = 0; i <= max_local; ++i) {
      ev.features[static_cast<std::size_t>(offset + i)].modality = static_cast<int>(m);
      ev.features[static_cast<std::size_t>(offset + i)].local = i;
    }
    for (FeatureRow r : local) {
      if (r.feature < 0 || !std::isfinite(r.residual) || !r.jacobian.allFinite() || !(r.weight >= 0)) {
        continue;  // a modality's bad row is dropped, never propagated into the solve
      }
      Evaluation::Feature& f = ev.features[static_cast<std::size_t>(offset + r.feature)];
      f.magnitude += r.residual * r.residual;
      f.base_weight = std::max(f.base_weight, r.weight);
      r.feature += offset;
      ev.rows.push_back(r);
      ev.row_modality.push_back(static_cast<int>(m));
    }
  }
  for (auto& f : ev.features) f.magnitude = std::sqrt(f.magnitude);
  // Robust scale per modality (their residuals differ in kind), from the median magnitude.
  for (std::size_t m = 0; m < modalities.size(); ++m) {
    std::vector<double> mags;
    for (const auto& f : ev.features)
      if (f.modality == static_cast<int>(m) && f.base_weight > 0) mags.push_back(f.magnitude);
    const double scale = std::max(o.robust_min_scale_px, 1.4826 * median(mags));
    for (auto& f : ev.features) {
      if (f.modality != static_cast<int>(m) || f.base_weight <= 0) continue;
      f.weight = f.base_weight * robust_weight(o.loss, f.magnitude, scale);
    }
  }
  double sum = 0.0;
  for (const auto& f : ev.features) {
    if (f.base_weight > 0) ++ev.usable;
    if (f.weight > 0) {
      ++ev.inliers;
      sum += f.magnitude;
    }
  }
  ev.e_av = ev.inliers > 0 ? sum / ev.inliers : 0.0;
  for (FeatureRow& r : ev.rows) {
    const auto& f = ev.features[static_cast<std::size_t>(r.feature)];
    r.weight = f.base_weight > 0 ? f.weight * (r.weight / f.base_weight) : 0.0;
  }
  return ev;
}

struct Solve {
  Vector6d step = Vector6d::Zero();
  double image_step_px = 0.0;  // rms over the solved rows of L V: how far the step moves the features
  Eigen::Matrix<double, 6, 6> pinv_h = Eigen::Matrix<double, 6, 6>::Zero();
  double weighted_sq = 0.0;
  int rows = 0;
  int rank = 0;
};

// V = -lambda pinv(L) e over the selected DOFs, via the normal equations' eigen-decomposition.
Solve solve(const Evaluation& ev, const RegistrationOptions& o) {
  std::vector<int> cols;
  for (int i = 0; i < 6; ++i)
    if (o.dof[static_cast<std::size_t>(i)]) cols.push_back(i);
  const int k = static_cast<int>(cols.size());
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(k, k);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(k);
  Solve s;
  Eigen::VectorXd j(k);
  for (const FeatureRow& r : ev.rows) {
    if (r.weight <= 0) continue;
    for (int c = 0; c < k; ++c) j(c) = r.jacobian(cols[static_cast<std::size_t>(c)]);
    h.noalias() += r.weight * j * j.transpose();
    g.noalias() += r.weight * r.residual * j;
    s.weighted_sq += r.weight * r.residual * r.residual;
    ++s.rows;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(h);
  const Eigen::VectorXd& lambda = es.eigenvalues();
  const double largest = lambda.size() > 0 ? lambda.maxCoeff() : 0.0;
  Eigen::MatrixXd pinv = Eigen::MatrixXd::Zero(k, k);
  for (int i = 0; i < k; ++i) {
    if (largest > 0 && lambda(i) > o.rank_tolerance * largest) {
      pinv += es.eigenvectors().col(i) * es.eigenvectors().col(i).transpose() / lambda(i);
      ++s.rank;
    }
  }
  const Eigen::VectorXd step = -o.gain * pinv * g;
  double moved_sq = 0.0;
  for (const FeatureRow& r : ev.rows) {
    if (r.weight <= 0) continue;
    double d = 0.0;
    for (int c = 0; c < k; ++c) d += r.jacobian(cols[static_cast<std::size_t>(c)]) * step(c);
    moved_sq += d * d;
  }
  s.image_step_px = s.rows > 0 ? std::sqrt(moved_sq / s.rows) : 0.0;
  for (int a = 0; a < k; ++a) {
    s.step(cols[static_cast<std::size_t>(a)]) = step(a);
    for (int b = 0; b < k; ++b)
      s.pinv_h(cols[static_cast<std::size_t>(a)], cols[static_cast<std::size_t>(b)]) = pinv(a, b);
  }
  return s;
}

}  // namespace

void RegistrationOptions::check() const {
  auto bad = [](const std::string& what) { throw Error("registration options: " + what); };
  if (!(gain > 0 && gain <= 2)) bad("gain must be in (0, 2]");
  if (!(e_av_bound_px >= 0)) bad("e_av_bound_px must be >= 0");
  if (max_iterations < 1) bad("max_iterations must be >= 1");
  if (!(min_step_mm >= 0) || !(min_step_rad >= 0)) bad("min_step_mm and min_step_rad must be >= 0");
  if (!(min_image_step_px >= 0)) bad("min_image_step_px must be >= 0");
  if (std::none_of(dof.begin(), dof.end(), [](bool b) { return b; })) bad("dof selects no degree of freedom");
  if (!rotation_centre_in_model.allFinite()) bad("rotation_centre_in_model must be finite");
  if (!(robust_min_scale_px > 0)) bad("robust_min_scale_px must be > 0");
  if (!(rank_tolerance > 0 && rank_tolerance < 1)) bad("rank_tolerance must be in (0, 1)");
  if (min_features < 1) bad("min_features must be >= 1");
  if (!(lost_e_av_px > 0)) bad("lost_e_av_px must be > 0");
  if (!(min_inlier_fraction >= 0 && min_inlier_fraction <= 1)) bad("min_inlier_fraction must be in [0, 1]");
  if (!(max_translation_mm > 0) || !(max_rotation_rad > 0)) bad("max_translation_mm and max_rotation_rad must be > 0");
}

RegistrationResult register_pose(const std::vector<RegistrationModality*>& modalities,
                                 const Eigen::Isometry3d& start, const RegistrationOptions& o, int first_iteration) {
  o.check();
  if (first_iteration < 0) throw Error("register_pose: first_iteration must be >= 0");
  if (modalities.empty()) throw Error("register_pose: no modality given");
  for (const auto* m : modalities)
    if (m == nullptr) throw Error("register_pose: null modality");
  RegistrationResult result;
  Eigen::Isometry3d pose = start;
  bool last_step_small = false, previous_image_step_small = false;
  Evaluation ev;
  Solve sol;
  for (int it = 0;; ++it) {
    LinearizationPoint at{pose, pose * o.rotation_centre_in_model, first_iteration + it};
    ev = evaluate(modalities, at, o);
    sol = solve(ev, o);
    result.e_av_history.push_back(ev.e_av);
    if (ev.usable < o.min_features) {
      std::ostringstream m;
      m << "too few features: " << ev.usable << " usable, at least " << o.min_features << " needed";
      result.lost = true;
      result.lost_reason = m.str();
      result.stop_reason = "lost";
      break;
    }
    if (ev.e_av < o.e_av_bound_px) {
      result.converged = true;
      result.stop_reason = "e_av below bound";
      break;
    }
    if (last_step_small) {
      result.converged = true;
      result.stop_reason = "step below tolerance";
      break;
    }
    if (it >= o.max_iterations) {
      result.stop_reason = "iteration limit";
      break;
    }
    pose = apply_twist(pose, sol.step, at.centre_in_world);
    result.iterations = it + 1;
    const bool image_step_small = sol.image_step_px < o.min_image_step_px;
    last_step_small = (sol.step.head<3>().norm() < o.min_step_mm && sol.step.tail<3>().norm() < o.min_step_rad) ||
                      (image_step_small && previous_image_step_small);
    previous_image_step_small = image_step_small;
    const double moved = (pose.translation() - start.translation()).norm();
    const double turned = Eigen::AngleAxisd(pose.linear() * start.linear().transpose()).angle();
    if (moved > o.max_translation_mm || turned > o.max_rotation_rad) {
      std::ostringstream m;
      m << "pose ran away: moved " << moved << " mm and turned " << turned << " rad from the start (limits "
        << o.max_translation_mm << " mm, " << o.max_rotation_rad << " rad)";
      result.lost = true;
      result.lost_reason = m.str();
      result.stop_reason = "lost";
      ev = evaluate(modalities, LinearizationPoint{pose, pose * o.rotation_centre_in_model, first_iteration + it + 1}, o);
      sol = solve(ev, o);
      break;
    }
  }
  result.world_from_model = pose;
  result.e_av_px = ev.e_av;
  result.feature_count = ev.usable;
  result.inlier_count = ev.inliers;
  result.rank = sol.rank;
  const double dof_left = std::max(1, sol.rows - sol.rank);
  result.covariance = (sol.weighted_sq / dof_left) * sol.pinv_h;
  for (const auto& f : ev.features) {
    if (f.base_weight <= 0) continue;
    result.residuals.push_back(
        {modalities[static_cast<std::size_t>(f.modality)]->name(), f.local, f.magnitude, f.weight});
  }
  if (!result.lost && ev.usable > 0 &&
      ev.inliers < o.min_inlier_fraction * static_cast<double>(ev.usable)) {
    std::ostringstream m;
    m << "too few inliers: " << ev.inliers << " of " << ev.usable << " features";
    result.lost = true;
    result.lost_reason = m.str();
  }
  if (!result.lost && ev.e_av > o.lost_e_av_px) {
    std::ostringstream m;
    m << "e_av " << ev.e_av << " px above the lost bound " << o.lost_e_av_px << " px";
    result.lost = true;
    result.lost_reason = m.str();
  }
  if (result.lost) result.converged = false;
  return result;
}

RegistrationUpdate registration_update(const std::vector<RegistrationModality*>& modalities,
                                       const Eigen::Isometry3d& world_from_model, int iteration,
                                       const RegistrationOptions& o) {
  if (modalities.empty()) throw Error("registration_update: no modality given");
  for (const auto* m : modalities)
    if (m == nullptr) throw Error("registration_update: null modality");
  const LinearizationPoint at{world_from_model, world_from_model * o.rotation_centre_in_model, iteration};
  const Evaluation ev = evaluate(modalities, at, o);
  const Solve sol = solve(ev, o);
  RegistrationUpdate u;
  u.twist = sol.step;
  u.world_from_model = apply_twist(world_from_model, sol.step, at.centre_in_world);
  u.e_av_px = ev.e_av;
  u.feature_count = ev.usable;
  u.inlier_count = ev.inliers;
  u.rank = sol.rank;
  return u;
}

RegistrationTracker::RegistrationTracker(const Eigen::Isometry3d& start, RegistrationOptions options)
    : world_from_model_(start), options_(std::move(options)) {
  options_.check();
}

const RegistrationResult& RegistrationTracker::track(const std::vector<RegistrationModality*>& modalities) {
  last_ = register_pose(modalities, world_from_model_, options_);
  ++frames_;
  if (last_.lost) {
    ++lost_frames_;
  } else {
    world_from_model_ = last_.world_from_model;
  }
  return last_;
}

PointModality::PointModality(const Camera& camera, std::vector<Eigen::Vector3d> points_in_model,
                             std::vector<Eigen::Vector2d> observed_pixels, std::string name)
    : camera_(camera), points_(std::move(points_in_model)), name_(std::move(name)) {
  if (points_.empty()) throw Error("point modality '" + name_ + "': no model point");
  set_observed(std::move(observed_pixels));
}

void PointModality::set_observed(std::vector<Eigen::Vector2d> observed_pixels) {
  if (observed_pixels.size() != points_.size()) {
    std::ostringstream m;
    m << "point modality '" << name_ << "': " << observed_pixels.size() << " observed pixels for "
      << points_.size() << " model points";
    throw Error(m.str());
  }
  observed_ = std::move(observed_pixels);
}

void PointModality::linearize(const LinearizationPoint& at, std::vector<FeatureRow>& rows) {
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const Eigen::Vector3d x = at.world_from_model * points_[i];
    const Eigen::Vector3d p = camera_.cam_from_world * x;
    if (camera_.is_pinhole() && !(p.z() > 0)) continue;  // behind the camera: no feature
    if (!observed_[i].allFinite()) continue;              // not observed in this frame
    const Eigen::Vector2d s_o = camera_.project(x);
    const Matrix26 l = point_interaction_matrix(camera_, x, at.centre_in_world);
    const int f = static_cast<int>(i);
    rows.push_back({s_o.x() - observed_[i].x(), l.row(0), 1.0, f});
    rows.push_back({s_o.y() - observed_[i].y(), l.row(1), 1.0, f});
  }
}

}  // namespace loupe::tracking
