// `loupe raycast`: what one camera of a scene sees at given pixels (model, part, 3D point in world
// and model coordinates, face normal, distance), by Embree ray casting of the scene's models.
// Output format: docs/raycast.md.
#include <charconv>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string_view>

#include "app/commands.h"
#include "core/error.h"
#include "core/json_reader.h"
#include "render/scene.h"
#include "tracking/ray_caster.h"

namespace loupe::app {
namespace {

struct RaycastArgs {
  std::string scene, camera, pixels, out;
};

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

double parse_number(std::string_view text, const std::string& where) {
  text = trim(text);
  double value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || text.empty() || !std::isfinite(value)) {
    throw Error(where + ": '" + std::string(text) + "' is not a number");
  }
  return value;
}

// "u,v;u,v;..." -> pixels; errors name the item.
std::vector<Eigen::Vector2d> parse_pixels(const std::string& text) {
  std::vector<Eigen::Vector2d> pixels;
  std::string_view rest(text);
  int item = 0;
  while (true) {
    const std::size_t semi = rest.find(';');
    const std::string_view token = trim(rest.substr(0, semi));
    ++item;
    const std::string where = "--pixels: item " + std::to_string(item) + " '" + std::string(token) + "'";
    const std::size_t comma = token.find(',');
    if (token.empty() || comma == std::string_view::npos || token.find(',', comma + 1) != std::string_view::npos) {
      throw Error(where + ": expected u,v");
    }
    pixels.emplace_back(parse_number(token.substr(0, comma), where), parse_number(token.substr(comma + 1), where));
    if (semi == std::string_view::npos) break;
    rest.remove_prefix(semi + 1);
  }
  return pixels;
}

nlohmann::json vec(const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

void run_raycast(const RaycastArgs& a) {
  const std::vector<Eigen::Vector2d> pixels = parse_pixels(a.pixels);
  const Scene scene = load_scene(a.scene);
  const Camera* found = nullptr;
  try {
    found = &scene.camera(a.camera);
  } catch (const std::exception& e) {
    throw with_context("--camera", e);
  }
  const Camera& camera = *found;
  const tracking::RayCaster caster(scene);
  const std::vector<tracking::RayHit> hits = caster.cast_pixels(camera, pixels);
  nlohmann::json list = nlohmann::json::array();
  int hit_count = 0;
  for (std::size_t i = 0; i < hits.size(); ++i) {
    const tracking::RayHit& h = hits[i];
    nlohmann::json j;
    j["pixel"] = {pixels[i].x(), pixels[i].y()};
    j["hit"] = h.hit;
    if (h.hit) {
      ++hit_count;
      j["model"] = caster.model_name(h.model);
      j["part"] = caster.part_name(h.model, h.part);
      j["point_world"] = vec(h.point_world);
      j["point_model"] = vec(h.point_model);
      j["normal"] = vec(h.normal_world);
      j["distance_mm"] = h.distance_mm;
    }
    list.push_back(std::move(j));
  }
  nlohmann::json doc;
  doc["scene"] = a.scene;
  doc["camera"] = a.camera;
  doc["hits"] = std::move(list);
  write_file_atomically(a.out, doc.dump(1) + "\n");
  std::cout << pixels.size() << " pixels, " << hit_count << " hits -> " << a.out << '\n';
}

}  // namespace

void add_raycast_command(CLI::App& app) {
  auto args = std::make_shared<RaycastArgs>();
  CLI::App* cmd = app.add_subcommand(
      "raycast", "What a scene camera sees at given pixels: model, part, 3D point, normal, distance");
  cmd->add_option("--scene", args->scene, "Scene file (JSON, see docs/scene-format.md)")->required();
  cmd->add_option("--camera", args->camera, "Name of the scene camera")->required();
  cmd->add_option("--pixels", args->pixels, "Pixels \"u,v;u,v;...\" (OpenCV convention)")->required();
  cmd->add_option("--out", args->out, "Output JSON file (docs/raycast.md)")->required();
  cmd->callback([args] { run_raycast(*args); });
}

}  // namespace loupe::app
