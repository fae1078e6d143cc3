// The contour modality: see contour_modality.h.
#include "tracking/contour_modality.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "core/error.h"

namespace loupe::tracking {
namespace {

constexpr int kMaxRadius = 64;
// The occlusion query starts this far off the surface, along the mean of the edge's two face
// normals: a silhouette sample's ray to the camera grazes its own facets, and a ray caster in
// single precision reports it hidden otherwise.
constexpr double kVisibilityLiftMm = 0.002;

// Bilinear grey value at (u, v); the caller keeps (u, v) inside [0, cols-1) x [0, rows-1).
inline double bilinear(const cv::Mat& g, double u, double v) {
  const int x = static_cast<int>(u), y = static_cast<int>(v);
  const double fx = u - x, fy = v - y;
  const std::uint8_t* r0 = g.ptr<std::uint8_t>(y) + x;
  const std::uint8_t* r1 = r0 + g.step[0];
  return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
}

}  // namespace

void ContourModalityOptions::check() const {
  auto bad = [](const std::string& w) { throw Error("contour modality options: " + w); };
  if (max_features < 1) bad("max_features must be >= 1");
  if (!(search_radius_px >= 1 && search_radius_px <= kMaxRadius)) bad("search_radius_px must be in [1, 64]");
  if (!(min_search_radius_px >= 1 && min_search_radius_px <= search_radius_px))
    bad("min_search_radius_px must be in [1, search_radius_px]");
  if (!(radius_shrink > 0 && radius_shrink <= 1)) bad("radius_shrink must be in (0, 1]");
  if (profile_width_px < 1 || profile_width_px % 2 == 0) bad("profile_width_px must be odd and >= 1");
  if (!(min_gradient > 0)) bad("min_gradient must be > 0");
  if (!(peak_fraction > 0 && peak_fraction <= 1)) bad("peak_fraction must be in (0, 1]");
}

ContourModality::ContourModality(std::shared_ptr<const ContourModel> model, const Camera& camera,
                                 ContourModalityOptions options, std::string name)
    : model_(std::move(model)), camera_(camera), options_(options), name_(std::move(name)) {
  if (!model_) throw Error("contour modality '" + name_ + "': no contour model");
  options_.check();
}

void ContourModality::set_image(const cv::Mat& image) {
  if (image.empty()) throw Error("contour modality '" + name_ + "': empty image");
  if (image.cols != camera_.width || image.rows != camera_.height) {
    std::ostringstream m;
    m << "contour modality '" << name_ << "': image is " << image.cols << " x " << image.rows << ", camera "
      << camera_.name << " is " << camera_.width << " x " << camera_.height;
    throw Error(m.str());
  }
  cv::Mat g = image;
  if (g.channels() == 3) cv::cvtColor(g, g, cv::COLOR_BGR2GRAY);
  else if (g.channels() == 4) cv::cvtColor(g, g, cv::COLOR_BGRA2GRAY);
  if (g.depth() == CV_16U) g.convertTo(g, CV_8U, 1.0 / 257.0);
  if (g.type() != CV_8UC1) throw Error("contour modality '" + name_ + "': image must be 8-bit grey, BGR or 16-bit grey");
  grey_ = g;
}

bool ContourModality::search_edge(const cv::Mat& g, const Eigen::Vector2d& p, const Eigen::Vector2d& n,
                                  double radius_px, const ContourModalityOptions& o, double* offset_px,
                                  double* gradient) {
  const int r = std::clamp(static_cast<int>(std::ceil(radius_px)), 1, kMaxRadius);
  const int half_w = o.profile_width_px / 2;
  const int pad = 3;  // smoothing (2) + derivative (1)
  const int len = 2 * (r + pad) + 1;
  // The profile must stay inside the image (with the bilinear's right/bottom neighbour).
  const Eigen::Vector2d t(-n.y(), n.x());
  const double reach = (r + pad) + half_w;
  if (p.x() - reach < 0 || p.y() - reach < 0 || p.x() + reach >= g.cols - 1 || p.y() + reach >= g.rows - 1)
    return false;
  std::array<double, 2 * (kMaxRadius + 3) + 1> prof{};
  for (int i = 0; i < len; ++i) {
    const double k = i - (r + pad);
    double s = 0;
    for (int j = -half_w; j <= half_w; ++j) {
      const Eigen::Vector2d q = p + k * n + j * t;
      s += bilinear(g, q.x(), q.y());
    }
    prof[static_cast<std::size_t>(i)] = s / (2 * half_w + 1);
  }
  // Smooth ([1 4 6 4 1]/16, sigma 1 px), then the central difference.
  std::array<double, 2 * (kMaxRadius + 3) + 1> sm{};
  for (int i = 2; i < len - 2; ++i) {
    const auto u = static_cast<std::size_t>(i);
    sm[u] = (prof[u - 2] + 4 * prof[u - 1] + 6 * prof[u] + 4 * prof[u + 1] + prof[u + 2]) / 16.0;
  }
  std::array<double, 2 * kMaxRadius + 3> grad{};  // grad[k + r + 1], k in [-r-1, r+1]
  for (int k = -r - 1; k <= r + 1; ++k) {
    const auto i = static_cast<std::size_t>(k + r + pad);
    grad[static_cast<std::size_t>(k + r + 1)] = 0.5 * (sm[i + 1] - sm[i - 1]);
  }
  auto at = [&](int k) { return grad[static_cast<std::size_t>(k + r + 1)]; };
  double strongest = 0;
  for (int k = -r; k <= r; ++k) strongest = std::max(strongest, std::abs(at(k)));
  if (strongest < o.min_gradient) return false;
  const double floor = std::max(o.min_gradient, o.peak_fraction * strongest);
  int best = 0;
  bool have = false;
  for (int k = -r; k <= r; ++k) {
    const double a = std::abs(at(k));
    if (a < floor || a < std::abs(at(k - 1)) || a <= std::abs(at(k + 1))) continue;  // a local maximum
    if (!have || std::abs(k) < std::abs(best)) {
      best = k;
      have = true;
    }
  }
  if (!have) return false;
  const double gm = std::abs(at(best - 1)), g0 = std::abs(at(best)), gp = std::abs(at(best + 1));
  const double denom = gm - 2 * g0 + gp;
  const double delta = denom < 0 ? std::clamp(0.5 * (gm - gp) / denom, -0.5, 0.5) : 0.0;
  *offset_px = best + delta;
  *gradient = at(best);
  return true;
}

void ContourModality::linearize(const LinearizationPoint& at, std::vector<FeatureRow>& rows) {
  if (grey_.empty()) throw Error("contour modality '" + name_ + "': no image set");
  correspondences_.clear();
  const ContourViewpoint view = ContourViewpoint::of(camera_, at.world_from_model);
  const auto& samples = model_->samples();
  candidates_.clear();
  for (const ContourEdge& e : model_->edges()) {
    if (!model_->edge_may_show(e, view)) continue;
    for (int i = 0; i < e.sample_count; ++i) {
      const int s = e.first_sample + i;
      if (model_->sample_shows(samples[static_cast<std::size_t>(s)], view)) candidates_.push_back(s);
    }
  }
  const double radius = std::max(options_.min_search_radius_px,
                                 options_.search_radius_px * std::pow(options_.radius_shrink, at.iteration));
  // Uniform thinning to the budget, then one batch occlusion test.
  const double stride = std::max(1.0, static_cast<double>(candidates_.size()) / options_.max_features);
  chosen_.clear();
  chosen_world_.clear();
  for (double f = 0; f < static_cast<double>(candidates_.size()); f += stride) {
    const int s = candidates_[static_cast<std::size_t>(f)];
    chosen_.push_back(s);
    chosen_world_.push_back(at.world_from_model * samples[static_cast<std::size_t>(s)].point);
  }
  chosen_visible_.assign(chosen_.size(), 1);
  if (visibility_ && !chosen_.empty()) {
    std::vector<Eigen::Vector3d> lifted(chosen_world_.size());
    for (std::size_t i = 0; i < chosen_.size(); ++i) {
      const ContourEdge& e = model_->edges()[static_cast<std::size_t>(samples[static_cast<std::size_t>(chosen_[i])].edge)];
      const Eigen::Vector3d n = e.normal_1 + e.normal_2;
      lifted[i] = chosen_world_[i];
      if (n.norm() > 1e-9) lifted[i] += kVisibilityLiftMm * (at.world_from_model.linear() * n.normalized());
    }
    visibility_(lifted, chosen_visible_);
  }
  const Eigen::Matrix3d cam_from_model_r = camera_.cam_from_world.linear() * at.world_from_model.linear();
  int feature = 0;
  for (std::size_t i = 0; i < chosen_.size(); ++i) {
    if (!chosen_visible_[i]) continue;
    const int s = chosen_[i];
    const ContourSample& sample = samples[static_cast<std::size_t>(s)];
    const Eigen::Vector3d& x = chosen_world_[i];
    const Eigen::Vector3d p = camera_.cam_from_world * x;
    if (camera_.is_pinhole() && !(p.z() > 0)) continue;
    const Eigen::Matrix<double, 2, 3> j = pixel_jacobian(camera_, p);
    const Eigen::Vector2d d2 = j * (cam_from_model_r * sample.direction);
    if (d2.norm() < 1e-6) continue;  // the edge is seen end-on
    const Eigen::Vector2d n = Eigen::Vector2d(-d2.y(), d2.x()).normalized();
    ContourCorrespondence c;
    c.sample = s;
    c.projected = camera_.project(x);
    c.normal = n;
    if (!c.projected.allFinite()) continue;
    c.found = search_edge(grey_, c.projected, n, radius, options_, &c.offset_px, &c.gradient);
    correspondences_.push_back(c);
    if (!c.found) continue;
    FeatureRow row;
    row.residual = -c.offset_px;  // n . (s_o - s*)
    const Eigen::Vector3d a = camera_.cam_from_world.linear().transpose() * (j.transpose() * n);
    row.jacobian.leftCols<3>() = a.transpose();
    row.jacobian.rightCols<3>() = (x - at.centre_in_world).cross(a).transpose();
    row.weight = 1.0;
    row.feature = feature++;
    rows.push_back(row);
  }
}

}  // namespace loupe::tracking
