#include "hw/bench_config.h"

#include <set>

#include "core/error.h"
#include "core/json_reader.h"
#include "core/units.h"

namespace loupe::hw {
namespace {

Eigen::Vector3d vec3(const JsonNode& node) {
  const auto v = node.as_doubles(3);
  return {v[0], v[1], v[2]};
}

std::pair<double, double> range(const JsonNode& node) {
  const auto v = node.as_doubles(2);
  if (!(v[1] > v[0])) node.fail("expected [min, max] with max > min");
  return {v[0], v[1]};
}

// Translation axes are configured in um and mm, rotations in deg: the keys say their unit.
AxisConfig axis_from_json(const JsonNode& n, const Scene& scene) {
  AxisConfig a;
  a.drive.name = n.at("name").as_string();
  const std::string type = n.at("type").as_string();
  if (type == "translation") {
    a.drive.kind = AxisKind::kTranslation;
    a.drive.resolution = um_to_mm(n.at("resolution_um").as_double());
    a.drive.max_speed = n.get_double("max_speed_mm_s", 1.0);
    a.drive.backlash = um_to_mm(n.get_double("backlash_um", 0.0));
    if (auto t = n.find("travel_mm")) std::tie(a.drive.min_position, a.drive.max_position) = range(*t);
    if (auto s = n.find("soft_limits_mm")) std::tie(a.limits.soft_min, a.limits.soft_max) = range(*s);
    a.limits.max_step = n.get_double("max_step_mm", 1e9);
    a.limits.max_speed = n.get_double("max_speed_mm_s", 1.0);
    a.drive.initial_position = n.get_double("initial_mm", 0.0);
  } else if (type == "rotation") {
    a.drive.kind = AxisKind::kRotation;
    a.drive.resolution = deg_to_rad(n.at("resolution_deg").as_double());
    a.drive.max_speed = deg_to_rad(n.get_double("max_speed_deg_s", 5.0));
    a.drive.backlash = deg_to_rad(n.get_double("backlash_deg", 0.0));
    if (auto t = n.find("travel_deg")) {
      const auto [lo, hi] = range(*t);
      a.drive.min_position = deg_to_rad(lo);
      a.drive.max_position = deg_to_rad(hi);
    }
    if (auto s = n.find("soft_limits_deg")) {
      const auto [lo, hi] = range(*s);
      a.limits.soft_min = deg_to_rad(lo);
      a.limits.soft_max = deg_to_rad(hi);
    }
    a.limits.max_step = deg_to_rad(n.get_double("max_step_deg", 1e9));
    a.limits.max_speed = deg_to_rad(n.get_double("max_speed_deg_s", 5.0));
    a.drive.initial_position = deg_to_rad(n.get_double("initial_deg", 0.0));
    if (auto p = n.find("pivot_mm")) a.pivot_mm = vec3(*p);
  } else {
    n.at("type").fail("expected 'translation' or 'rotation'");
  }
  a.drive.lag_time_s = n.get_double("lag_s", a.drive.lag_time_s);
  // A direction is a vector, or "optical_axis:CAMERA" for a focus drive along that camera's z.
  const JsonNode d = n.at("direction");
  if (d.raw().is_string()) {
    const std::string spec = d.as_string();
    const std::string prefix = "optical_axis:";
    if (spec.rfind(prefix, 0) != 0) d.fail("expected [x, y, z] or \"optical_axis:CAMERA\"");
    const std::string cam = spec.substr(prefix.size());
    if (!scene.has_camera(cam)) d.fail("the scene has no camera '" + cam + "'");
    a.direction = scene.camera(cam).cam_from_world.inverse().linear().col(2);
  } else {
    a.direction = vec3(d);
    if (a.direction.norm() < 1e-9) d.fail("must be non-zero");
    a.direction.normalize();
  }
  try {
    a.drive.check();
    a.limits.check(a.drive.name);
  } catch (const Error& e) {
    n.fail(e.what());
  }
  return a;
}

}  // namespace

TruthDeviations TruthDeviations::as_made() const {
  TruthDeviations d = *this;
  for (double* sigma : {&d.camera_position_mm, &d.camera_rotation_deg, &d.focal_length_rel, &d.principal_point_px,
                        &d.part_position_mm, &d.part_rotation_deg, &d.part_scale_rel, &d.axis_misalignment_deg,
                        &d.axis_scale_rel}) {
    *sigma *= deviation_scale;
  }
  d.deviation_scale = 1.0;
  return d;
}

BenchConfig load_bench_config(const std::filesystem::path& file) {
  const JsonDocument doc(file);
  const JsonNode root = doc.root();
  BenchConfig c;
  c.file = file;
  c.name = root.get_string("name", file.stem().string());
  const JsonNode scene_node = root.at("scene");
  try {
    c.nominal = load_scene(file.parent_path() / scene_node.as_string());
  } catch (const Error& e) {
    scene_node.fail(e.what());
  }
  if (auto s = root.find("seed")) {
    if (!s->raw().is_number_unsigned()) s->fail("expected a non-negative integer");
    c.seed = s->raw().get<std::uint64_t>();
  }
  if (auto t = root.find("truth")) {
    TruthDeviations& d = c.truth;
    const std::pair<const char*, double*> keys[] = {
        {"camera_position_sigma_mm", &d.camera_position_mm},
        {"camera_rotation_sigma_deg", &d.camera_rotation_deg},
        {"focal_length_sigma_rel", &d.focal_length_rel},
        {"principal_point_sigma_px", &d.principal_point_px},
        {"part_position_sigma_mm", &d.part_position_mm},
        {"part_rotation_sigma_deg", &d.part_rotation_deg},
        {"part_scale_sigma_rel", &d.part_scale_rel},
        {"axis_misalignment_sigma_deg", &d.axis_misalignment_deg},
        {"axis_scale_sigma_rel", &d.axis_scale_rel}};
    for (const std::string& k : t->keys()) {
      if (k == "deviation_scale") {
        const JsonNode& n = t->at(k);
        d.deviation_scale = n.as_double();
        if (!(d.deviation_scale > 0 && d.deviation_scale <= 100)) n.fail("expected a number in (0, 100]");
        continue;
      }
      if (k == "part_seed") {
        const JsonNode& n = t->at(k);
        if (!n.raw().is_number_unsigned() || n.raw().get<std::uint64_t>() >= (std::uint64_t{1} << 53)) {
          n.fail("expected an integer in [0, 2^53)");
        }
        d.part_seed = n.raw().get<std::uint64_t>();
        continue;
      }
      bool known = false;
      for (const auto& [name, target] : keys) {
        if (k == name) {
          *target = t->at(k).as_double();
          if (*target < 0) t->at(k).fail("a standard deviation must be >= 0");
          known = true;
        }
      }
      if (!known) t->at(k).fail("unknown key");
    }
  }
  std::set<std::string> axis_names;
  if (auto stages = root.find("stages")) {
    for (const JsonNode& s : stages->items()) {
      StageConfig stage;
      stage.name = s.at("name").as_string();
      if (auto r = s.find("role")) {
        try {
          stage.role = stage_role_from_string(r->as_string());
        } catch (const Error& e) {
          r->fail(e.what());
        }
      }
      if (auto m = s.find("carries_models")) {
        for (const JsonNode& x : m->items()) stage.carries_models.push_back(scene_model_name(x, c.nominal));
      }
      if (auto m = s.find("carries_cameras")) {
        for (const JsonNode& x : m->items()) stage.carries_cameras.push_back(scene_camera_name(x, c.nominal));
      }
      for (const JsonNode& a : s.at("axes").items()) {
        AxisConfig axis = axis_from_json(a, c.nominal);
        if (!axis_names.insert(axis.drive.name).second) a.at("name").fail("duplicate axis name");
        stage.axes.push_back(axis);
      }
      c.stages.push_back(std::move(stage));
    }
  }
  if (auto cams = root.find("cameras")) {
    for (const JsonNode& x : cams->items()) {
      CameraImagingConfig ic;
      ic.camera = scene_camera_name(x.at("name"), c.nominal);
      if (auto z = x.find("zoom_range")) {
        std::tie(ic.zoom_min, ic.zoom_max) = range(*z);
        if (!(ic.zoom_min > 0) || ic.zoom_min > 1 || ic.zoom_max < 1) {
          z->fail("expected [min, max] with 0 < min <= 1 <= max (1: the scene's intrinsics)");
        }
      }
      if (auto im = x.find("imaging")) {
        ic.imaging = im->raw();
        ic.key_path = im->path();
      }
      c.cameras.push_back(ic);
    }
  }
  if (auto hw = root.find("hardware")) {
    HardwareConfig h;
    if (auto cams = hw->find("cameras")) {
      for (const JsonNode& x : cams->items()) {
        HardwareCameraConfig hc;
        hc.name = scene_camera_name(x.at("name"), c.nominal);
        hc.driver = x.at("driver").as_string();
        if (hc.driver != "aravis" && hc.driver != "opencv" && hc.driver != "sequence") {
          x.at("driver").fail("expected aravis, opencv or sequence");
        }
        hc.device = x.at("device").as_string();
        hc.pixel_format = x.get_string("pixel_format", hc.pixel_format);
        hc.timeout_s = x.get_double("timeout_s", hc.timeout_s);
        h.cameras.push_back(hc);
      }
    }
    if (auto axes = hw->find("axes")) {
      for (const JsonNode& x : axes->items()) {
        HardwareAxisConfig ha;
        ha.name = x.at("name").as_string();
        if (axis_names.count(ha.name) == 0) x.at("name").fail("no axis '" + ha.name + "' in \"stages\"");
        ha.driver = x.at("driver").as_string();
        if (ha.driver != "shot") x.at("driver").fail("expected shot");
        ha.port = x.at("port").as_string();
        if (auto b = x.find("baud")) ha.baud = b->as_int();
        if (auto r = x.find("rtscts")) ha.rtscts = r->as_bool();
        ha.channel = x.at("channel").as_int();
        if (auto t = x.find("timeout_ms")) ha.timeout_ms = t->as_int();
        const bool per_um = x.has("pulses_per_um");
        ha.pulses_per_unit_cfg = x.at(per_um ? "pulses_per_um" : "pulses_per_deg").as_double();
        h.axes.push_back(ha);
      }
    }
    c.hardware = h;
  }
  if (auto contacts = root.find("contacts")) {
    for (const JsonNode& x : contacts->items()) c.contacts.push_back(contact_rule_from_json(x, c.nominal));
  }
  return c;
}

}  // namespace loupe::hw
