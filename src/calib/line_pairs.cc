#include "calib/line_pairs.h"

#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/json_reader.h"

namespace loupe::calib {
namespace {

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

Eigen::Vector2d read_pixel(const JsonNode& node) {
  const std::vector<double> v = node.as_doubles(2);
  for (double x : v) {
    if (!std::isfinite(x)) node.fail("expected finite pixel coordinates");
  }
  return {v[0], v[1]};
}

Eigen::Vector3d read_point(const JsonNode& node) {
  const std::vector<double> v = node.as_doubles(3);
  for (double x : v) {
    if (!std::isfinite(x)) node.fail("expected finite coordinates (mm)");
  }
  return {v[0], v[1], v[2]};
}

nlohmann::json to_json(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

}  // namespace

void validate_line_pairs(const LinePairSet& set, const std::string& where,
                         const LinePairLimits& limits) {
  if (set.pairs.size() < limits.min_pairs) {
    throw Error(where + ": pairs: " + std::to_string(set.pairs.size()) +
                " line pairs given, the virtual calibration needs at least " +
                std::to_string(limits.min_pairs) + " (paper 002, §III.B: 7 parameters)");
  }
  for (std::size_t i = 0; i < set.pairs.size(); ++i) {
    const LinePair& p = set.pairs[i];
    const std::string key = where + ": pairs[" + std::to_string(i) + "]";
    if (!p.image[0].allFinite() || !p.image[1].allFinite()) throw Error(key + ".image: not finite");
    if (!p.model[0].allFinite() || !p.model[1].allFinite()) throw Error(key + ".model: not finite");
    const double li = (p.image[1] - p.image[0]).norm();
    if (!(li >= limits.min_image_length_px)) {
      throw Error(key + ".image: degenerate segment (endpoints " + fmt(li) +
                  " px apart, need at least " + fmt(limits.min_image_length_px) + " px)");
    }
    const double lm = (p.model[1] - p.model[0]).norm();
    if (!(lm >= limits.min_model_length_mm)) {
      throw Error(key + ".model: degenerate segment (points " + fmt(lm) + " mm apart)");
    }
  }
  for (std::size_t i = 0; i < set.check_points.size(); ++i) {
    const CheckPoint& c = set.check_points[i];
    if (!c.image.allFinite() || !c.model.allFinite()) {
      throw Error(where + ": check_points[" + std::to_string(i) + "]: not finite");
    }
  }
}

LinePairSet line_pairs_from_json(const JsonNode& root, const LinePairLimits& limits) {
  LinePairSet set;
  const JsonNode pairs = root.at("pairs");
  for (const JsonNode& item : pairs.items()) {
    const JsonNode image = item.at("image");
    const JsonNode model = item.at("model");
    if (image.size() != 2) image.fail("expected two endpoints [[u1,v1],[u2,v2]]");
    if (model.size() != 2) model.fail("expected two points [[x1,y1,z1],[x2,y2,z2]]");
    LinePair p;
    p.image = {read_pixel(image.at(std::size_t{0})), read_pixel(image.at(std::size_t{1}))};
    p.model = {read_point(model.at(std::size_t{0})), read_point(model.at(std::size_t{1}))};
    set.pairs.push_back(p);
  }
  if (const auto checks = root.find("check_points")) {
    for (const JsonNode& item : checks->items()) {
      set.check_points.push_back({read_pixel(item.at("image")), read_point(item.at("model"))});
    }
  }
  validate_line_pairs(set, root.file().empty() ? std::string("<json>") : root.file(), limits);
  return set;
}

LinePairSet load_line_pairs(const std::filesystem::path& file, const LinePairLimits& limits) {
  const JsonDocument doc(file);
  return line_pairs_from_json(doc.root(), limits);
}

nlohmann::json line_pairs_to_json(const LinePairSet& set) {
  nlohmann::json j;
  j["pairs"] = nlohmann::json::array();
  for (const LinePair& p : set.pairs) {
    j["pairs"].push_back({{"image", {to_json(p.image[0]), to_json(p.image[1])}},
                          {"model", {to_json(p.model[0]), to_json(p.model[1])}}});
  }
  j["check_points"] = nlohmann::json::array();
  for (const CheckPoint& c : set.check_points) {
    j["check_points"].push_back({{"image", to_json(c.image)}, {"model", to_json(c.model)}});
  }
  return j;
}

void save_line_pairs(const LinePairSet& set, const std::filesystem::path& file) {
  write_file_atomically(file, line_pairs_to_json(set).dump(1) + "\n");
}

}  // namespace loupe::calib
