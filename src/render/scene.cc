#include "render/scene.h"

#include <algorithm>
#include <map>

#include "core/error.h"
#include "core/json_reader.h"
#include "render/model_io.h"

namespace loupe {
namespace {

template <typename T, typename Names>
[[noreturn]] void missing(const std::string& what, const std::string& name, const Names& items) {
  std::string list;
  for (const T& item : items) list += (list.empty() ? "" : ", ") + item.name;
  throw Error("scene has no " + what + " named '" + name + "' (available: " + list + ")");
}

Eigen::Vector3f color_from_json(const JsonNode& node) {
  const auto v = node.as_doubles(3);
  for (double c : v) {
    if (c < 0) node.fail("colour components must be >= 0");
  }
  return Eigen::Vector3d(v[0], v[1], v[2]).cast<float>();
}

}  // namespace

bool Scene::has_camera(const std::string& name) const {
  return std::any_of(cameras.begin(), cameras.end(), [&](const Camera& c) { return c.name == name; });
}

bool Scene::has_model(const std::string& name) const {
  return std::any_of(models.begin(), models.end(), [&](const SceneModel& m) { return m.name == name; });
}

const Camera& Scene::camera(const std::string& name) const {
  for (const auto& c : cameras) {
    if (c.name == name) return c;
  }
  missing<Camera>("camera", name, cameras);
}

SceneModel& Scene::model(const std::string& name) {
  for (auto& m : models) {
    if (m.name == name) return m;
  }
  missing<SceneModel>("model", name, models);
}

const SceneModel& Scene::model(const std::string& name) const {
  return const_cast<Scene*>(this)->model(name);
}

std::vector<DirectionalLight> Scene::default_lights() {
  return {{Eigen::Vector3d(-0.3, 0.4, -1.0).normalized(), {0.8f, 0.8f, 0.8f}},
          {Eigen::Vector3d(0.5, -0.6, -0.3).normalized(), {0.3f, 0.3f, 0.32f}}};
}

Scene load_scene(const std::filesystem::path& file) {
  const JsonDocument doc(file);
  const JsonNode root = doc.root();
  const std::filesystem::path base = file.parent_path();
  Scene scene;
  std::map<std::pair<std::string, std::string>, std::shared_ptr<const Model>> loaded;
  for (const JsonNode& m : root.at("models").items()) {
    SceneModel sm;
    sm.name = m.at("name").as_string();
    for (const auto& other : scene.models) {
      if (other.name == sm.name) m.at("name").fail("duplicate model name '" + sm.name + "'");
    }
    const JsonNode path_node = m.at("path");
    const std::filesystem::path path = base / path_node.as_string();
    ModelLoadOptions options;
    options.units = m.get_string("units", "mm");
    const auto key = std::make_pair(path.lexically_normal().string(), options.units);
    if (auto it = loaded.find(key); it != loaded.end()) {
      sm.model = it->second;
    } else {
      try {
        sm.model = std::make_shared<const Model>(load_model(path, options));
      } catch (const std::exception& e) {
        path_node.fail(e.what());
      }
      loaded[key] = sm.model;
    }
    if (auto t = m.find("world_from_model")) sm.world_from_model = t->as_isometry();
    if (auto c = m.find("color")) sm.color = color_from_json(*c);
    if (auto v = m.find("visible")) sm.visible = v->as_bool();
    scene.models.push_back(std::move(sm));
  }
  for (const JsonNode& c : root.at("cameras").items()) {
    Camera cam = camera_from_json(c);
    for (const auto& other : scene.cameras) {
      if (other.name == cam.name) c.at("name").fail("duplicate camera name '" + cam.name + "'");
    }
    scene.cameras.push_back(std::move(cam));
  }
  if (auto lights = root.find("lights")) {
    if (lights->size() > static_cast<std::size_t>(kMaxLights)) {
      lights->fail("at most " + std::to_string(kMaxLights) + " lights are supported");
    }
    for (const JsonNode& l : lights->items()) {
      const std::string type = l.get_string("type", "directional");
      if (type != "directional") l.at("type").fail("only 'directional' lights are supported");
      DirectionalLight light;
      const auto d = l.at("direction").as_doubles(3);
      light.direction_in_world = Eigen::Vector3d(d[0], d[1], d[2]);
      if (light.direction_in_world.norm() < 1e-12) l.at("direction").fail("must be non-zero");
      light.direction_in_world.normalize();
      light.color = l.has("color") ? color_from_json(l.at("color")) : Eigen::Vector3f(1, 1, 1);
      light.color *= static_cast<float>(l.get_double("intensity", 1.0));
      scene.lights.push_back(light);
    }
  } else {
    scene.lights = Scene::default_lights();
  }
  if (auto b = root.find("background")) scene.background = color_from_json(*b);
  if (auto a = root.find("ambient")) scene.ambient = color_from_json(*a);
  if (auto list = root.find("annotations")) {
    for (const JsonNode& a : list->items()) {
      const std::string name = a.as_string();
      const auto slash = name.find('/');
      if (slash == std::string::npos) a.fail("expected 'model/datum'");
      const std::string model_name = name.substr(0, slash), datum_name = name.substr(slash + 1);
      if (!scene.has_model(model_name)) a.fail("no model named '" + model_name + "'");
      if (scene.model(model_name).model->find_datum(datum_name) == nullptr) {
        a.fail("model '" + model_name + "' has no datum '" + datum_name + "'");
      }
      scene.annotations.push_back(name);
    }
  }
  return scene;
}

std::string scene_model_name(const JsonNode& node, const Scene& scene) {
  const std::string name = node.as_string();
  if (!scene.has_model(name)) node.fail("the scene has no model '" + name + "'");
  return name;
}

std::string scene_camera_name(const JsonNode& node, const Scene& scene) {
  const std::string name = node.as_string();
  if (!scene.has_camera(name)) node.fail("the scene has no camera '" + name + "'");
  return name;
}

std::vector<std::string> part_id_names(const Scene& scene) {
  std::vector<std::string> names{"background"};
  for (const auto& m : scene.models) {
    if (!m.visible) continue;
    for (const auto& p : m.model->parts) names.push_back(m.name + "/" + p.name);
  }
  return names;
}

}  // namespace loupe
