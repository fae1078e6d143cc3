// `loupe view`: a scene camera in a window (GLFW), rendered by the same renderer as headless runs.
#include <iostream>

#include "app/commands.h"
#include "core/image_io.h"
#include "render/glfw_window.h"
#include "render/renderer.h"
#include "render/scene.h"

namespace loupe::app {
namespace {

struct ViewArgs {
  std::string scene, camera, screenshot;
  int frames = 0;  // 0: until the window is closed
  int window_width = 1224;
};

void run_view(const ViewArgs& a) {
  const Scene scene = load_scene(a.scene);
  const Camera& camera = scene.camera(a.camera);
  const int w = a.window_width;
  const int h = std::max(1, w * camera.height / camera.width);
  auto window = GlfwWindow::create(w, h, "loupe view: " + camera.name);
  std::cout << window->description() << '\n';
  Renderer renderer(*window);
  const RenderResult r = renderer.render(scene, camera);
  for (int frame = 0; (a.frames == 0 || frame < a.frames) && !window->should_close(); ++frame) {
    window->present(r.color);
    if (!a.screenshot.empty() && (a.frames != 0 && frame == a.frames - 1)) {
      write_image_atomically(a.screenshot, window->read_back_buffer());
      std::cout << a.screenshot << '\n';
    }
    window->swap_buffers();
    window->poll_events();
  }
}

}  // namespace

void add_view_command(CLI::App& app) {
  auto args = std::make_shared<ViewArgs>();
  CLI::App* cmd = app.add_subcommand("view", "Show a scene camera in a window (needs a display)");
  cmd->add_option("--scene", args->scene, "Scene file")->required();
  cmd->add_option("--camera", args->camera, "Scene camera")->required();
  cmd->add_option("--frames", args->frames, "Close after this many frames (0: when the window is closed)");
  cmd->add_option("--screenshot", args->screenshot, "Save the window's last frame here (needs --frames)");
  cmd->add_option("--width", args->window_width, "Window width in pixels")->check(CLI::Range(64, 8192));
  cmd->callback([args] { run_view(*args); });
}

}  // namespace loupe::app
