#include "assembly/paper000_features.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <set>

#include "core/error.h"
#include "core/log.h"
#include "tracking/profile_edge_search.h"

namespace loupe::assembly {
namespace {

Eigen::Vector2d lerp(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double t) { return a + t * (b - a); }

PredictedLine make_line(const std::string& name, const std::string& camera, const Eigen::Vector2d& p1,
                        const Eigen::Vector2d& p2) {
  return {name, camera, p1, p2, Line2d::through_points(p1, p2)};
}

const Datum& datum_of(const SceneModel& sm, const std::string& name) {
  if (!sm.model) throw Error("paper 000 features: model '" + sm.name + "' has no geometry");
  const Datum* d = sm.model->find_datum(name);
  if (d == nullptr) throw Error("paper 000 features: model '" + sm.name + "' has no datum '" + name + "'");
  return *d;
}

// The part of segment p1-p2 inside the camera's image shrunk by `margin` px (Liang-Barsky);
// nullopt when none of it is.
std::optional<std::pair<Eigen::Vector2d, Eigen::Vector2d>> clip_to_image(const Eigen::Vector2d& p1, const Eigen::Vector2d& p2,
                                                                         const Camera& cam, double margin) {
  const Eigen::Vector2d d = p2 - p1;
  double t0 = 0.0, t1 = 1.0;
  const double lo[2] = {margin, margin}, hi[2] = {cam.width - 1 - margin, cam.height - 1 - margin};
  for (int k = 0; k < 2; ++k) {
    for (const auto& [q, r] : {std::pair{-d(k), p1(k) - lo[k]}, std::pair{d(k), hi[k] - p1(k)}}) {
      if (q == 0.0) {
        if (r < 0.0) return std::nullopt;
        continue;
      }
      const double t = r / q;
      if (q < 0.0) t0 = std::max(t0, t);
      else t1 = std::min(t1, t);
    }
  }
  if (t1 <= t0) return std::nullopt;
  return std::pair{Eigen::Vector2d(p1 + t0 * d), Eigen::Vector2d(p1 + t1 * d)};
}

}  // namespace

Scene nominal_scene_after(const hw::BenchConfig& config, const std::map<std::string, double>& travel) {
  std::set<std::string> known;
  for (const auto& stage : config.stages) {
    for (const auto& axis : stage.axes) known.insert(axis.drive.name);
  }
  for (const auto& [name, value] : travel) {
    if (!known.count(name)) throw Error("nominal kinematics: the bench has no axis '" + name + "'");
    if (!std::isfinite(value)) throw Error("nominal kinematics: travel of '" + name + "' is not finite");
  }
  Scene scene = config.nominal;
  auto motion_of = [&](const std::string& name, bool camera) {
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    for (const auto& stage : config.stages) {
      const auto& list = camera ? stage.carries_cameras : stage.carries_models;
      if (std::find(list.begin(), list.end(), name) == list.end()) continue;
      for (const auto& axis : stage.axes) {
        const auto it = travel.find(axis.drive.name);
        const double t = it == travel.end() ? 0.0 : it->second;
        Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
        if (axis.drive.kind == hw::AxisKind::kTranslation) {
          m.translation() = t * axis.direction;
        } else {
          m = Eigen::Translation3d(axis.pivot_mm) * Eigen::AngleAxisd(t, axis.direction) *
              Eigen::Translation3d(-axis.pivot_mm);
        }
        motion = motion * m;
      }
    }
    return motion;
  };
  for (auto& sm : scene.models) sm.world_from_model = motion_of(sm.name, false) * sm.world_from_model;
  for (auto& cam : scene.cameras) {
    cam.cam_from_world = (motion_of(cam.name, true) * cam.cam_from_world.inverse()).inverse();
  }
  return scene;
}

std::vector<PredictedLine> predict_b_lines(const Scene& scene, const Paper000Geometry& g) {
  const SceneModel& b = scene.model(g.model_b);
  const Camera& c1 = scene.camera(g.top_camera);
  std::vector<PredictedLine> out;
  std::vector<Eigen::Vector3d> corners;  // model frame, on the levers' top face
  for (int r = 1; r <= g.levers; ++r) {
    const Eigen::Vector3d p = datum_of(b, "P" + std::to_string(r)).point;
    const Eigen::Vector3d q = datum_of(b, "Q" + std::to_string(r)).point;
    corners.push_back(p);
    corners.push_back(q);
    Eigen::Vector3d e = 0.5 * (p + q);
    e.z() = 0.0;
    e.normalize();
    auto proj = [&](const Eigen::Vector3d& x) { return c1.project(b.world_from_model * x); };
    const std::string rs = std::to_string(r);
    out.push_back(make_line("L_b" + rs, c1.name, proj(q + 0.1 * (p - q)), proj(p - 0.1 * (p - q))));
    out.push_back(make_line("L_p" + rs, c1.name, proj(p - g.side_edge_from_mm * e), proj(p - g.side_edge_to_mm * e)));
    out.push_back(make_line("L_q" + rs, c1.name, proj(q - g.side_edge_from_mm * e), proj(q - g.side_edge_to_mm * e)));
  }
  for (std::size_t k = 0; k < g.side_cameras.size(); ++k) {
    const Camera& cam = scene.camera(g.side_cameras[k]);
    const std::string i = cam.name.size() > 1 ? cam.name.substr(1) : cam.name;  // "C2" -> "2"
    auto proj = [&](const Eigen::Vector3d& x, double z) {
      return cam.project(b.world_from_model * Eigen::Vector3d(x.x(), x.y(), z));
    };
    const double zm = 0.5 * (g.b_side_from_z_mm + g.b_side_to_z_mm);
    std::size_t left = 0, right = 0;
    for (std::size_t c = 0; c < corners.size(); ++c) {
      if (proj(corners[c], zm).x() < proj(corners[left], zm).x()) left = c;
      if (proj(corners[c], zm).x() > proj(corners[right], zm).x()) right = c;
    }
    out.push_back(make_line("L_" + i + "b4", cam.name, proj(corners[left], g.b_side_to_z_mm),
                            proj(corners[left], g.b_side_from_z_mm)));
    out.push_back(make_line("L_" + i + "b5", cam.name, proj(corners[right], g.b_side_to_z_mm),
                            proj(corners[right], g.b_side_from_z_mm)));
    const Eigen::Vector2d tl = proj(corners[left], 0.0), tr = proj(corners[right], 0.0);
    // The tip line is searched on the outer part of the levers' bottom faces: the helix core ends
    // a little below them in the middle (assets/models/README.md).
    out.push_back(make_line("L_" + i + "b_tip", cam.name, lerp(tl, tr, g.b_tip_from), lerp(tl, tr, g.b_tip_to)));
  }
  return out;
}

std::vector<PredictedLine> predict_a_lines(const Scene& scene, const Paper000Geometry& g) {
  const SceneModel& a = scene.model(g.model_a);
  const Camera& c1 = scene.camera(g.top_camera);
  std::vector<PredictedLine> out;
  for (int r = 1; r <= g.levers; ++r) {
    const Datum& d = datum_of(a, "groove_" + std::to_string(r));
    if (d.kind != Datum::Kind::kSegment) throw Error("paper 000 features: A's groove_" + std::to_string(r) + " is not a segment");
    const Eigen::Vector2d s = c1.project(a.world_from_model * d.point);
    const Eigen::Vector2d e = c1.project(a.world_from_model * d.other);
    out.push_back(make_line("L_a" + std::to_string(r), c1.name, lerp(s, e, 0.15), lerp(s, e, 0.85)));
  }
  const Eigen::Vector3d axis = a.world_from_model.linear() * Eigen::Vector3d::UnitZ();
  for (const std::string& name : g.side_cameras) {
    const Camera& cam = scene.camera(name);
    const std::string i = cam.name.size() > 1 ? cam.name.substr(1) : cam.name;
    const Eigen::Vector3d view = cam.cam_from_world.linear().row(2).transpose();
    const Eigen::Vector3d across = view.cross(axis).normalized();
    auto rim = [&](double sign, double z) {
      return cam.project(a.world_from_model * Eigen::Vector3d(0, 0, z) + sign * g.a_outer_radius_mm * across);
    };
    const double zm = 0.5 * (g.a_side_from_z_mm + g.a_side_to_z_mm);
    const double s = rim(1.0, zm).x() < rim(-1.0, zm).x() ? 1.0 : -1.0;  // s: the left one
    // As much of each silhouette as the image shows: the longer the segment, the better its angle.
    for (const auto& [name, side] : {std::pair{"a4", s}, std::pair{"a5", -s}}) {
      const Eigen::Vector2d top = rim(side, g.a_side_to_z_mm), bottom = rim(side, g.a_side_from_z_mm);
      const auto clipped = clip_to_image(top, bottom, cam, g.image_margin_px);
      if (clipped && (clipped->second - clipped->first).norm() > 50.0) {
        out.push_back(make_line("L_" + i + name, cam.name, clipped->first, clipped->second));
      } else {
        out.push_back(make_line("L_" + i + name, cam.name, top, bottom));  // the search says it is outside
      }
    }
  }
  return out;
}

PredictedCircle predict_a_contour(const Scene& scene, const Paper000Geometry& g) {
  const SceneModel& a = scene.model(g.model_a);
  const Camera& c1 = scene.camera(g.top_camera);
  const Eigen::Vector3d top = a.world_from_model * datum_of(a, "top_centre").point;
  const Eigen::Vector3d cam_x = c1.cam_from_world.linear().row(0).transpose();
  PredictedCircle c;
  c.centre = c1.project(top);
  c.radius_px = (c1.project(top + g.a_outer_radius_mm * cam_x) - c.centre).norm();
  return c;
}

tracking::LineExtractorOptions FeatureMeasureOptions::default_extractor() {
  tracking::LineExtractorOptions o;
  o.canny_low = 10.0;
  o.canny_high = 25.0;
  return o;
}

namespace {

bool has_profile_fallback(const std::string& name, const FeatureMeasureOptions& options) {
  for (const std::string& suffix : options.profile_fallback_lines) {
    if (name.size() >= suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) return true;
  }
  return false;
}

// The edge near prediction `p` from profiles across it, in the search's roi only (smoothing the
// whole frame would cost tens of ms).
std::optional<tracking::ExtractedLine> profile_edge_line(const cv::Mat& image, const cv::Rect& roi, const PredictedLine& p,
                                                         const FeatureMeasureOptions& options, std::string& why) {
  cv::Mat grey = image(roi);
  if (grey.channels() != 1) cv::cvtColor(grey, grey, cv::COLOR_BGR2GRAY);
  const cv::Mat smooth = tracking::smoothed_for_edge_search(grey, options.profile_blur_px);
  const Eigen::Vector2d origin(roi.x, roi.y);
  const auto seg =
      tracking::search_profile_edge(smooth, p.p1 - origin, p.p2 - origin, options.max_offset_px, options.profile_min_step, why);
  if (!seg) return std::nullopt;
  const Eigen::Vector2d a = (*seg)[0] + origin, b = (*seg)[1] + origin;
  if ((b - a).norm() < options.min_length_fraction * (p.p2 - p.p1).norm()) {
    why = "the agreeing stations span " + std::to_string(static_cast<int>((b - a).norm())) + " px";
    return std::nullopt;
  }
  // Lines are undirected here: the turn from the prediction modulo pi.
  if (std::abs(std::remainder(Line2d::through_points(a, b).angle() - p.line.angle(), M_PI)) > options.angle_tolerance_rad) {
    why = "the edge found turns more than the angle tolerance from the prediction";
    return std::nullopt;
  }
  tracking::ExtractedLine l;
  l.line = Line2d::through_points(a, b);
  l.p1 = a;
  l.p2 = b;
  l.confidence = 0.5;
  return l;
}

}  // namespace

std::vector<MeasuredLine> measure_lines(const cv::Mat& image, const std::vector<PredictedLine>& predicted,
                                        const FeatureMeasureOptions& options) {
  if (image.empty()) throw Error("paper 000 features: empty image");
  const cv::Rect full(0, 0, image.cols, image.rows);
  std::vector<MeasuredLine> out;
  for (const PredictedLine& p : predicted) {
    MeasuredLine m;
    m.predicted = p;
    // The margin goes across the line only: along it the search stops where the prediction
    // does, so the fit stays off the corners and rims where the edge bends (a lever's rounded
    // corners, A's top rim 0.1 mm above its side lines).
    const Eigen::Vector2d n = Eigen::Vector2d(p.line.a, p.line.b).normalized() * options.roi_margin_px;
    const Eigen::Vector2d lo = p.p1.cwiseMin(p.p2) - n.cwiseAbs(), hi = p.p1.cwiseMax(p.p2) + n.cwiseAbs();
    const int u0 = static_cast<int>(std::floor(lo.x())), v0 = static_cast<int>(std::floor(lo.y()));
    const int u1 = static_cast<int>(std::ceil(hi.x())), v1 = static_cast<int>(std::ceil(hi.y()));
    const cv::Rect roi = cv::Rect(u0, v0, u1 - u0, v1 - v0) & full;
    if (roi.width < 8 || roi.height < 8) {
      m.failure = p.name + ": the predicted segment lies outside " + p.camera + "'s image";
      out.push_back(m);
      continue;
    }
    tracking::LineSearch search;
    search.roi = roi;
    search.expected_angle_rad = p.line.angle();
    search.angle_tolerance_rad = options.angle_tolerance_rad;
    search.expected_line = p.line;
    search.max_offset_px = options.max_offset_px;
    search.max_lines = 4;
    const tracking::LineExtraction ex = tracking::extract_lines(image, search, options.extractor);
    const double min_length = options.min_length_fraction * (p.p2 - p.p1).norm();
    for (const auto& l : ex.lines) {  // nearest the prediction first
      if ((l.p2 - l.p1).norm() >= min_length) {
        m.found = l;
        break;
      }
    }
    if (!ex.ok()) {
      m.failure = p.name + " (" + p.camera + "): " + ex.failure;
    } else if (!m.found) {
      m.failure = p.name + " (" + p.camera + "): no segment of at least " + std::to_string(static_cast<int>(min_length)) +
                  " px (" + std::to_string(static_cast<int>(100 * options.min_length_fraction)) + " % of the predicted one)";
    }
    if (!m.found && has_profile_fallback(p.name, options)) {
      std::string why;
      if (auto l = profile_edge_line(image, roi, p, options, why)) {
        LOUPE_LOG(kDebug, "paper 000 features: " << m.failure << "; found by profiles instead");
        m.found = *l;
        m.failure.clear();
      } else {
        m.failure += "; by profiles: " + why;
      }
    }
    out.push_back(m);
  }
  return out;
}

const tracking::ExtractedLine& found_line(const std::vector<MeasuredLine>& lines, const std::string& name) {
  for (const MeasuredLine& m : lines) {
    if (m.predicted.name != name) continue;
    if (!m.found) throw Error("paper 000 features: line " + name + " not found: " + m.failure);
    return *m.found;
  }
  throw Error("paper 000 features: no line called " + name + " was searched");
}

std::vector<PredictedLine> lines_of_camera(const std::vector<PredictedLine>& lines, const std::string& camera) {
  std::vector<PredictedLine> out;
  for (const PredictedLine& l : lines) {
    if (l.camera == camera) out.push_back(l);
  }
  return out;
}

}  // namespace loupe::assembly
