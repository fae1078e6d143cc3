#pragma once
// Shared by the GL tests: one EGL context per test process, and tiny hand-made models.
#include <memory>

#include "render/egl_context.h"
#include "render/model.h"
#include "render/renderer.h"
#include "render/scene.h"

namespace loupe::testing {

// The process-wide headless context and a renderer on it (created on first use).
inline Renderer& shared_renderer() {
  static std::unique_ptr<EglContext> context = EglContext::create();
  static Renderer renderer(*context);
  return renderer;
}

// One flat triangle (both faces shaded alike by the two-sided shader).
inline std::shared_ptr<const Model> triangle_model(const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                                                   const Eigen::Vector3f& c) {
  Model m;
  m.name = "triangle";
  Part p;
  p.name = "face";
  p.positions = {a, b, c};
  const Eigen::Vector3f n = (b - a).cross(c - a).normalized();
  p.normals = {n, n, n};
  p.indices = {0, 1, 2};
  m.parts.push_back(p);
  return std::make_shared<const Model>(std::move(m));
}

// An axis-aligned box centred at the origin, with sharp creases (24 vertices).
inline std::shared_ptr<const Model> box_model(const Eigen::Vector3f& size, const std::string& name = "box") {
  Model m;
  m.name = name;
  Part p;
  p.name = "body";
  const Eigen::Vector3f h = size / 2;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign = -1; sign <= 1; sign += 2) {
      Eigen::Vector3f n = Eigen::Vector3f::Zero();
      n[axis] = static_cast<float>(sign);
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      const auto base = static_cast<std::uint32_t>(p.positions.size());
      for (int k = 0; k < 4; ++k) {
        Eigen::Vector3f q;
        q[axis] = sign * h[axis];
        q[u] = ((k == 1 || k == 2) ? 1.0f : -1.0f) * h[u];
        q[v] = (k >= 2 ? 1.0f : -1.0f) * h[v];
        p.positions.push_back(q);
        p.normals.push_back(n);
      }
      if (sign > 0) {
        p.indices.insert(p.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
      } else {
        p.indices.insert(p.indices.end(), {base, base + 2, base + 1, base, base + 3, base + 2});
      }
    }
  }
  m.parts.push_back(p);
  return std::make_shared<const Model>(std::move(m));
}

}  // namespace loupe::testing
