#include "calib/intrinsics_points_file.h"

#include "core/error.h"
#include "core/json_reader.h"

namespace loupe::calib {

PointsFile load_points_file(const std::filesystem::path& file) {
  const JsonDocument doc(file);
  const JsonNode root = doc.root();
  PointsFile p;
  const JsonNode size = root.at("image_size");
  if (size.size() != 2) size.fail("expected [width, height]");
  p.image_size = cv::Size(size.at(0).as_int(), size.at(1).as_int());
  if (p.image_size.width <= 0 || p.image_size.height <= 0) size.fail("width and height must be > 0");
  const JsonNode views = root.at("views");
  if (views.size() == 0) views.fail("expected at least one view");
  for (const JsonNode& v : views.items()) {
    CalibrationView view;
    view.name = v.has("name") ? v.at("name").as_string() : v.path();
    const JsonNode object = v.at("object_points");
    const JsonNode image = v.at("image_points");
    for (const JsonNode& q : object.items()) {
      const std::vector<double> xyz = q.as_doubles(3);
      view.object_points.emplace_back(static_cast<float>(xyz[0]), static_cast<float>(xyz[1]),
                                      static_cast<float>(xyz[2]));
    }
    for (const JsonNode& q : image.items()) {
      const std::vector<double> uv = q.as_doubles(2);
      view.image_points.emplace_back(static_cast<float>(uv[0]), static_cast<float>(uv[1]));
    }
    if (view.object_points.size() != view.image_points.size()) {
      v.fail(std::to_string(view.object_points.size()) + " object_points but " +
             std::to_string(view.image_points.size()) + " image_points");
    }
    if (view.object_points.size() < 4) {
      v.fail("at least 4 correspondences needed, got " + std::to_string(view.object_points.size()));
    }
    p.views.push_back(std::move(view));
  }
  return p;
}

}  // namespace loupe::calib
