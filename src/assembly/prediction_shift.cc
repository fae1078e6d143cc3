#include "assembly/prediction_shift.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/units.h"

namespace loupe::assembly {
namespace {

struct Candidates {
  Eigen::Vector2d normal;      // of the predicted line
  double allowed_px = 0.0;     // residual within which it agrees with a shift
  std::vector<double> offset;  // of each found edge from the predicted line, along normal (px)
};

// How far each found edge near `p` lies from it, along its normal.
Candidates candidates_of(const cv::Mat& image, const PredictedLine& p, const ShiftSearchOptions& o) {
  Candidates c;
  c.normal = p.line.normal();
  const double m = o.search_margin_px;
  const cv::Rect full(0, 0, image.cols, image.rows);
  const int u0 = static_cast<int>(std::floor(std::min(p.p1.x(), p.p2.x()) - m));
  const int v0 = static_cast<int>(std::floor(std::min(p.p1.y(), p.p2.y()) - m));
  const int u1 = static_cast<int>(std::ceil(std::max(p.p1.x(), p.p2.x()) + m));
  const int v1 = static_cast<int>(std::ceil(std::max(p.p1.y(), p.p2.y()) + m));
  const cv::Rect roi = cv::Rect(u0, v0, u1 - u0, v1 - v0) & full;
  if (roi.width < 8 || roi.height < 8) return c;
  tracking::LineSearch search;
  search.roi = roi;
  search.expected_angle_rad = p.line.angle();
  search.angle_tolerance_rad = o.features.angle_tolerance_rad;
  search.expected_line = p.line;
  search.max_offset_px = m;
  search.max_lines = o.candidates_per_line;
  const tracking::LineExtraction ex = tracking::extract_lines(image, search, o.features.extractor);
  for (const auto& l : ex.lines) c.offset.push_back(p.line.signed_distance(0.5 * (l.p1 + l.p2)));
  return c;
}

// Residual of the edge nearest the shift's prediction for line k (infinity when it has none).
double best_residual(const Candidates& c, const Eigen::Vector2d& t, double* offset = nullptr) {
  double best = std::numeric_limits<double>::infinity();
  const double expected = c.normal.dot(t);
  for (double d : c.offset) {
    if (std::abs(d - expected) < best) {
      best = std::abs(d - expected);
      if (offset != nullptr) *offset = d;
    }
  }
  return best;
}

}  // namespace

void ShiftSearchOptions::check() const {
  if (!(search_margin_px > 0.0)) throw Error("prediction shift: search margin must be > 0 px");
  if (candidates_per_line < 1) throw Error("prediction shift: candidates per line must be >= 1");
  if (!(inlier_px > 0.0)) throw Error("prediction shift: inlier distance must be > 0 px");
  if (!(scale_tolerance >= 0.0 && scale_tolerance < 0.2)) throw Error("prediction shift: scale tolerance must be in [0, 0.2)");
  if (!(min_crossing_deg > 0.0 && min_crossing_deg < 90.0)) throw Error("prediction shift: crossing angle must be in (0, 90) deg");
  if (min_agreeing < 1) throw Error("prediction shift: at least one line must agree");
}

PredictionShift find_prediction_shift(const cv::Mat& image, const std::vector<PredictedLine>& predicted,
                                      const ShiftSearchOptions& options) {
  options.check();
  if (image.empty()) throw Error("prediction shift: empty image");
  PredictionShift out;
  if (predicted.empty()) {
    out.failure = "no predicted line to search";
    return out;
  }
  out.camera = predicted.front().camera;
  for (const auto& p : predicted) {
    if (p.camera != out.camera) throw Error("prediction shift: lines of cameras " + out.camera + " and " + p.camera);
  }
  std::vector<Candidates> cands;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (const auto& p : predicted) centre += 0.5 * (p.p1 + p.p2) / static_cast<double>(predicted.size());
  for (const auto& p : predicted) {
    cands.push_back(candidates_of(image, p, options));
    const double from_centre = std::abs(p.line.normal().dot(0.5 * (p.p1 + p.p2) - centre));
    cands.back().allowed_px = options.inlier_px + options.scale_tolerance * from_centre;
  }
  out.lines_searched = static_cast<int>(predicted.size());

  // Hypotheses: each edge of each pair of crossing lines fixes a shift; an edge of a line that
  // crosses none fixes the shift along its normal. The one most lines agree with wins, ties to the
  // smaller residual, then to the smaller shift.
  const double min_sine = std::sin(deg_to_rad(options.min_crossing_deg));
  std::vector<Eigen::Vector2d> hypotheses;
  bool any_crossing = false;
  for (std::size_t i = 0; i < cands.size(); ++i) {
    for (std::size_t j = i + 1; j < cands.size(); ++j) {
      Eigen::Matrix2d n;
      n.row(0) = cands[i].normal.transpose();
      n.row(1) = cands[j].normal.transpose();
      if (std::abs(n.determinant()) < min_sine) continue;
      any_crossing = true;
      for (double di : cands[i].offset) {
        for (double dj : cands[j].offset) hypotheses.push_back(n.inverse() * Eigen::Vector2d(di, dj));
      }
    }
  }
  if (!any_crossing) {
    for (const auto& c : cands) {
      for (double d : c.offset) hypotheses.push_back(d * c.normal);
    }
    // And the shift half-way between an edge of each of two parallel lines: a shift taken from one
    // line leaves the whole of a scale error between them on the other (a part's two silhouettes,
    // 1800 px apart in a side camera 0.8 % off its nominal scale: 14 px), where each line's
    // tolerance allows that scale only over its own distance from the lines' centre.
    for (std::size_t i = 0; i < cands.size(); ++i) {
      for (std::size_t j = i + 1; j < cands.size(); ++j) {
        for (double di : cands[i].offset) {
          for (double dj : cands[j].offset) hypotheses.push_back(0.5 * (di * cands[i].normal + dj * cands[j].normal));
        }
      }
    }
  }
  if (hypotheses.empty()) {
    out.failure = "no edge near " + std::string(any_crossing ? "two crossing" : "any") + " predicted line of " + out.camera;
    return out;
  }
  int best_count = -1;
  double best_cost = std::numeric_limits<double>::infinity();
  Eigen::Vector2d best_t = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& t : hypotheses) {
    int count = 0;
    double cost = 0.0;
    for (const auto& c : cands) {
      const double r = best_residual(c, t);
      if (r < c.allowed_px) ++count, cost += r;
    }
    if (count > best_count || (count == best_count && cost < best_cost - 1e-9) ||
        (count == best_count && std::abs(cost - best_cost) <= 1e-9 && t.norm() < best_t.norm())) {
      best_count = count, best_cost = cost, best_t = t;
    }
  }
  // Least squares over the agreeing lines; along directions no agreeing line constrains, the
  // hypothesis stays (minimum-norm correction).
  Eigen::MatrixXd a(best_count, 2);
  Eigen::VectorXd b(best_count);
  int row = 0;
  for (std::size_t k = 0; k < cands.size(); ++k) {
    double d = 0.0;
    if (best_residual(cands[k], best_t, &d) >= cands[k].allowed_px) continue;
    a.row(row) = cands[k].normal.transpose();
    b(row) = d - cands[k].normal.dot(best_t);
    out.agreeing.push_back(predicted[k].name);
    ++row;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeThinU | Eigen::ComputeThinV);
  svd.setThreshold(min_sine);
  const Eigen::Vector2d t = best_t + svd.solve(b);
  double ss = 0.0;
  for (int r = 0; r < row; ++r) ss += std::pow(a.row(r).dot(t - best_t) - b(r), 2);
  out.shift_px = t;
  out.lines_agreeing = best_count;
  out.rms_px = std::sqrt(ss / std::max(1, row));
  bool crossing_agree = false;
  for (int i = 0; i < row && !crossing_agree; ++i) {
    for (int j = i + 1; j < row; ++j) {
      if (std::abs(a(i, 0) * a(j, 1) - a(i, 1) * a(j, 0)) >= min_sine) crossing_agree = true;
    }
  }
  if (best_count < options.min_agreeing) {
    std::string detail;
    for (std::size_t k = 0; k < cands.size(); ++k) {
      const double r = best_residual(cands[k], best_t);
      detail += (detail.empty() ? "" : ", ") + predicted[k].name + ": " + std::to_string(cands[k].offset.size()) +
                " edges" + (std::isfinite(r) ? ", nearest " + std::to_string(static_cast<int>(std::lround(r))) + " px off" : "");
    }
    out.failure = std::to_string(best_count) + " of " + std::to_string(out.lines_searched) + " predicted lines of " +
                  out.camera + " agree on a shift (need " + std::to_string(options.min_agreeing) + "; " + detail + ")";
  } else if (any_crossing && !crossing_agree) {
    out.failure = "the predicted lines of " + out.camera + " that agree on a shift are all parallel";
  }
  return out;
}

std::vector<PredictedLine> shift_predictions(const std::vector<PredictedLine>& predicted, const Eigen::Vector2d& shift) {
  std::vector<PredictedLine> out;
  out.reserve(predicted.size());
  for (const auto& p : predicted) {
    PredictedLine q = p;
    q.p1 += shift;
    q.p2 += shift;
    q.line = Line2d::through_points(q.p1, q.p2);
    out.push_back(q);
  }
  return out;
}

}  // namespace loupe::assembly
