#include "core/camera.h"

#include <cmath>

#include "core/error.h"
#include "core/json_reader.h"

namespace loupe {

Eigen::Vector2d Camera::project(const Eigen::Vector3d& point_in_world) const {
  const Eigen::Vector3d p = cam_from_world * point_in_world;
  return std::visit([&](const auto& in) { return in.project(p); }, intrinsics);
}

Ray Camera::unproject(const Eigen::Vector2d& pixel) const {
  const Eigen::Isometry3d world_from_cam = cam_from_world.inverse();
  if (is_pinhole()) {
    return {world_from_cam.translation(), world_from_cam.linear() * pinhole().unproject(pixel)};
  }
  return {world_from_cam * telecentric().unproject(pixel),
          world_from_cam.linear().col(2).normalized()};
}

void Camera::validate() const {
  const std::string who = "camera '" + name + "'";
  if (width <= 0 || height <= 0) throw Error(who + ": width and height must be positive");
  if (!(far_mm > near_mm)) throw Error(who + ": far_mm must be greater than near_mm");
  if (is_pinhole()) {
    const auto& in = pinhole();
    if (!(in.fx > 0 && in.fy > 0)) throw Error(who + ": K must have positive fx and fy");
    if (!(near_mm > 0)) throw Error(who + ": a pinhole camera needs near_mm > 0");
  } else {
    const auto& in = telecentric();
    if (!(in.sx != 0 && in.sy != 0 && std::isfinite(in.sx) && std::isfinite(in.sy))) {
      throw Error(who + ": px_per_mm must be non-zero");
    }
  }
}

Camera camera_from_json(const JsonNode& node) {
  Camera cam;
  cam.name = node.at("name").as_string();
  const std::string model = node.at("model").as_string();
  cam.width = node.at("width").as_int();
  cam.height = node.at("height").as_int();
  if (cam.width <= 0) node.at("width").fail("must be positive");
  if (cam.height <= 0) node.at("height").fail("must be positive");
  cam.cam_from_world = node.at("cam_from_world").as_isometry();
  if (model == "pinhole") {
    const Eigen::Matrix3d K = node.at("K").as_matrix(3, 3);
    if (K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1) {
      node.at("K").fail("expected an upper-triangular K with K[2][2] = 1");
    }
    if (!(K(0, 0) > 0 && K(1, 1) > 0)) node.at("K").fail("fx and fy must be positive");
    std::array<double, 5> dist{0, 0, 0, 0, 0};
    if (auto d = node.find("distortion")) {
      const auto v = d->as_doubles();
      if (v.size() != 4 && v.size() != 5) d->fail("expected [k1, k2, p1, p2] or [k1, k2, p1, p2, k3]");
      for (std::size_t i = 0; i < v.size(); ++i) dist[i] = v[i];
    }
    cam.intrinsics = PinholeIntrinsics::from_K(K, dist);
    cam.near_mm = node.get_double("near_mm", 1.0);
    cam.far_mm = node.get_double("far_mm", 1000.0);
    if (!(cam.near_mm > 0)) node.at("near_mm").fail("must be positive for a pinhole camera");
  } else if (model == "telecentric") {
    const auto s = node.at("px_per_mm").as_doubles(2);
    const auto c = node.at("principal_point").as_doubles(2);
    if (s[0] == 0 || s[1] == 0) node.at("px_per_mm").fail("must be non-zero");
    cam.intrinsics = TelecentricIntrinsics{s[0], s[1], c[0], c[1]};
    cam.near_mm = node.get_double("near_mm", -500.0);
    cam.far_mm = node.get_double("far_mm", 500.0);
  } else {
    node.at("model").fail("unknown camera model '" + model + "' (expected pinhole or telecentric)");
  }
  if (!(cam.far_mm > cam.near_mm)) node.fail("far_mm must be greater than near_mm");
  return cam;
}

}  // namespace loupe
