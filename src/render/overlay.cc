#include "render/overlay.h"

#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace loupe {
namespace {

cv::Mat to_bgr(const cv::Mat& image) {
  if (image.depth() != CV_8U) throw Error("overlay: the real image must be 8-bit");
  cv::Mat bgr;
  if (image.channels() == 1) {
    cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  } else if (image.channels() == 3) {
    bgr = image.clone();
  } else if (image.channels() == 4) {
    cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
  } else {
    throw Error("overlay: the real image must have 1, 3 or 4 channels");
  }
  return bgr;
}

// Colour of each rendered pixel: the part's colour where given, else the shaded rendering (or the
// edge colour in edges-only mode).
cv::Mat layer_colors(const RenderResult& r, const OverlayOptions& o, const cv::Size& size) {
  cv::Mat layer;
  if (o.edges_only) {
    layer = cv::Mat(size, CV_8UC3, o.edge_color);
  } else if (!r.color.empty()) {
    layer = r.color.clone();
  } else if (o.part_colors.empty()) {
    throw Error("overlay: the rendering has no colour output and no part colours were given");
  } else {
    layer = cv::Mat(size, CV_8UC3, cv::Scalar::all(128));
  }
  if (!o.part_colors.empty()) {
    if (r.part_ids.empty()) throw Error("overlay: part colours need the rendering's part ids");
    for (const auto& [id, color] : o.part_colors) {
      cv::Mat where;
      cv::compare(r.part_ids, id, where, cv::CMP_EQ);
      layer.setTo(color, where);
    }
  }
  return layer;
}

std::string format_annotation(const OverlayAnnotation& a) {
  if (!a.coordinates_mm) return a.label;
  char buf[160];
  std::snprintf(buf, sizeof(buf), "%s (%.4f, %.4f, %.4f) mm", a.label.c_str(), a.coordinates_mm->x(),
                a.coordinates_mm->y(), a.coordinates_mm->z());
  return buf;
}

}  // namespace

cv::Mat compose_overlay(const cv::Mat& real, const RenderResult& r, const OverlayOptions& o,
                        const std::vector<OverlayAnnotation>& annotations) {
  if (o.opacity < 0 || o.opacity > 1) throw Error("overlay: opacity must be in [0, 1]");
  cv::Mat out = to_bgr(real);
  const cv::Mat& where = o.edges_only ? r.edges : r.mask;
  if (where.empty()) {
    throw Error(std::string("overlay: the rendering has no ") + (o.edges_only ? "edge" : "mask") +
                " output");
  }
  if (where.size() != out.size()) {
    throw Error("overlay: real image " + std::to_string(out.cols) + "x" + std::to_string(out.rows) +
                " and rendering " + std::to_string(where.cols) + "x" + std::to_string(where.rows) +
                " differ in size");
  }
  const cv::Mat layer = layer_colors(r, o, out.size());
  cv::Mat blended;
  cv::addWeighted(out, 1.0 - o.opacity, layer, o.opacity, 0.0, blended);
  blended.copyTo(out, where);

  const double font = o.font_scale > 0 ? o.font_scale : std::max(0.4, out.rows / 1800.0);
  const int thickness = std::max(1, static_cast<int>(font * 1.5));
  for (const auto& a : annotations) {
    if (!a.pixel.allFinite()) continue;
    const cv::Point p(static_cast<int>(std::lround(a.pixel.x())), static_cast<int>(std::lround(a.pixel.y())));
    cv::drawMarker(out, p, o.annotation_color, cv::MARKER_CROSS, static_cast<int>(20 * font), thickness);
    const std::string text = format_annotation(a);
    int baseline = 0;
    const cv::Size text_size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, font, thickness, &baseline);
    // Right of the marker, or left of it where the label would leave the image.
    const int gap = static_cast<int>(12 * font);
    cv::Point at = p + cv::Point(gap, -gap);
    if (at.x + text_size.width > out.cols) at.x = p.x - gap - text_size.width;
    if (at.y - text_size.height < 0) at.y = p.y + gap + text_size.height;
    cv::putText(out, text, at, cv::FONT_HERSHEY_SIMPLEX, font, o.annotation_color, thickness, cv::LINE_AA);
  }
  return out;
}

std::vector<OverlayAnnotation> datum_annotations(const Scene& scene, const Camera& camera,
                                                 const std::vector<std::string>& names) {
  std::vector<OverlayAnnotation> out;
  for (const auto& full : names) {
    const auto slash = full.find('/');
    if (slash == std::string::npos) {
      throw Error("datum '" + full + "': expected 'model/datum'");
    }
    const SceneModel& sm = scene.model(full.substr(0, slash));
    const Datum& d = sm.model->datum(full.substr(slash + 1));
    Eigen::Vector3d p = d.point;
    if (d.kind == Datum::Kind::kSegment) p = 0.5 * (d.point + d.other);
    const Eigen::Vector3d in_world = sm.world_from_model * p;
    out.push_back({full, camera.project(in_world), in_world});
  }
  return out;
}

}  // namespace loupe
