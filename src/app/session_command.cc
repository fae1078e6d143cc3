// `loupe session`: renders every camera of a scene (default: the paper-002 bench) headless (colour,
// mask, depth, part ids, edges and an annotated AR view) into an output folder and prints the
// paths: a look at what each camera of a scene sees. The procedures run under `loupe run`.
#include <chrono>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "app/commands.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/json_reader.h"
#include "render/distortion_warp.h"
#include "render/egl_context.h"
#include "render/overlay.h"
#include "render/renderer.h"
#include "render/scene.h"

namespace loupe::app {
namespace {

struct SessionArgs {
  std::string scene;
  std::string out = "out";
  std::string egl_platform = "auto";
};

// All cameras' annotated views side by side, each scaled to the same height.
cv::Mat contact_sheet(const std::vector<cv::Mat>& views, int height) {
  std::vector<cv::Mat> scaled;
  for (const auto& v : views) {
    cv::Mat s;
    cv::resize(v, s, {v.cols * height / v.rows, height}, 0, 0, cv::INTER_AREA);
    scaled.push_back(s);
  }
  cv::Mat sheet;
  cv::hconcat(scaled, sheet);
  return sheet;
}

void run_session(const SessionArgs& a) {
  const std::filesystem::path scene_path =
      a.scene.empty() ? default_asset_dir() / "scenes" / "paper002.json" : std::filesystem::path(a.scene);
  const std::filesystem::path out_dir = a.out;
  std::cout << "loupe session: scene " << scene_path.string() << '\n' << std::flush;
  const Scene scene = load_scene(scene_path);
  auto context = EglContext::create(egl_platform_from_string(a.egl_platform));
  std::cout << "renderer: " << context->description() << '\n' << std::flush;
  Renderer renderer(*context);

  RenderRequest request;
  request.color = request.mask = request.depth = request.part_ids = request.edges = true;
  nlohmann::json summary;
  summary["scene"] = scene_path.string();
  summary["renderer"] = context->description();
  std::vector<cv::Mat> views;
  std::size_t index = 0;
  for (const Camera& camera : scene.cameras) {
    ++index;
    std::cout << "[" << index << "/" << scene.cameras.size() << "] " << camera.name << ": rendering "
              << camera.width << "x" << camera.height << (camera.is_pinhole() ? " pinhole" : " telecentric")
              << " ..." << std::flush;
    const auto start = std::chrono::steady_clock::now();
    RenderResult r = renderer.render(scene, camera, request);
    // A camera with lens distortion images the world distorted: warp every output alike.
    if (camera.is_pinhole() && camera.pinhole().has_distortion()) {
      DistortionWarp(camera.pinhole(), {camera.width, camera.height}).apply_to(r, scene.background_bgr());
    }
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    std::cout << " " << static_cast<int>(ms) << " ms\n" << std::flush;

    OverlayOptions overlay;
    overlay.edges_only = true;
    overlay.opacity = 1.0;
    const cv::Mat annotated =
        compose_overlay(r.color, r, overlay, datum_annotations(scene, camera, scene.annotations));
    views.push_back(annotated);

    const std::filesystem::path dir = out_dir / camera.name;
    const std::pair<const char*, const cv::Mat*> files[] = {
        {"color.png", &r.color}, {"mask.png", &r.mask},   {"depth_mm.tiff", &r.depth_mm},
        {"ids.png", &r.part_ids}, {"edges.png", &r.edges}, {"annotated.png", &annotated}};
    nlohmann::json& entry = summary["cameras"][camera.name];
    entry["render_ms"] = ms;
    for (const auto& [name, image] : files) {
      const std::filesystem::path path = dir / name;
      write_image_atomically(path, *image);
      entry["files"][name] = path.string();
      std::cout << "  " << path.string() << '\n';
    }
    entry["part_names"] = r.part_names;
    entry["covered_px"] = cv::countNonZero(r.mask);
  }
  if (!views.empty()) {
    const std::filesystem::path sheet = out_dir / "overview.png";
    write_image_atomically(sheet, contact_sheet(views, 600));
    summary["overview"] = sheet.string();
    std::cout << sheet.string() << '\n';
  }
  const std::filesystem::path summary_path = out_dir / "session.json";
  write_file_atomically(summary_path, summary.dump(2) + "\n");
  std::cout << summary_path.string() << '\n';
}

}  // namespace

void add_session_command(CLI::App& app) {
  auto args = std::make_shared<SessionArgs>();
  CLI::App* cmd = app.add_subcommand(
      "session", "Render every camera of a scene (default: the paper-002 bench) headless into --out: colour, "
                 "mask, depth, part ids, edges and the AR view of each");
  cmd->add_option("--scene", args->scene, "Scene file (default: assets/scenes/paper002.json)");
  cmd->add_option("--out", args->out, "Output folder (default: out)");
  cmd->add_option("--egl-platform", args->egl_platform, "auto, device or surfaceless")
      ->check(CLI::IsMember({"auto", "device", "surfaceless"}));
  cmd->callback([args] { run_session(*args); });
}

}  // namespace loupe::app
