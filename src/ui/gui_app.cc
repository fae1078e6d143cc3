#include "ui/gui_app.h"

#include <chrono>
#include <cstdlib>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <thread>

#include "core/error.h"
#include "core/image_io.h"
#include "core/log.h"
#include "render/gl.h"

namespace loupe::ui {

void require_display() {
  const char* display = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  if ((display == nullptr || *display == '\0') && (wayland == nullptr || *wayland == '\0')) {
    throw Error(
        "no display: DISPLAY is not set, so there is no screen to open the window on. Run loupe gui in a desktop "
        "session, or under a virtual display: xvfb-run -a -s \"-screen 0 1920x1080x24\" loupe gui");
  }
}

GuiApp::GuiApp(GuiOptions options) : options_(std::move(options)) {
  require_display();
  window_ = GlfwWindow::create(options_.width, options_.height, "loupe", options_.visible);
  LOUPE_LOG(kInfo, "gui: " << window_->description());
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;  // a fixed layout: nothing to remember between runs
  ImGui::StyleColorsDark();
  ImGui_ImplGlfw_InitForOpenGL(window_->handle(), true);
  ImGui_ImplOpenGL3_Init("#version 410 core");
  workstation_ = std::make_unique<assembly::Workstation>(options_.workstation);
  ui_ = std::make_unique<WorkstationWindow>(*workstation_);
  // Queued: the worker carries it out once the bench is open.
  if (!options_.wizard_camera.empty()) workstation_->open_wizard(options_.wizard_camera);
}

GuiApp::~GuiApp() {
  ui_.reset();  // its textures live on the window's context
  workstation_.reset();
  window_->make_current();
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
}

bool GuiApp::frame() {
  const auto t0 = std::chrono::steady_clock::now();
  window_->make_current();
  window_->poll_events();
  if (window_->should_close()) return false;
  ImGui_ImplOpenGL3_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  driver_.apply(ImGui::GetIO(), ui_->rects());
  ImGui::NewFrame();
  const cv::Size fb = window_->framebuffer_size();
  const ImVec2 display = ImGui::GetIO().DisplaySize;
  ui_->draw(display.x, display.y);
  ImGui::Render();
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glViewport(0, 0, fb.width, fb.height);
  glClearColor(0.08f, 0.08f, 0.09f, 1);
  glClear(GL_COLOR_BUFFER_BIT);
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
  if (want_capture_) {
    last_frame_ = window_->read_back_buffer();
    want_capture_ = false;
  }
  window_->swap_buffers();
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ui_->add_frame_time(ms);
  // No vsync under Xvfb: cap the frame rate so the UI leaves the cores to the worker.
  const double budget_ms = 1000.0 / options_.max_fps;
  if (ms < budget_ms) std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(budget_ms - ms));
  return true;
}

bool GuiApp::run_until(const std::function<bool()>& done, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (!frame()) return false;
    if (done()) return true;
  }
  return done();
}

cv::Mat GuiApp::screenshot(const std::filesystem::path& file) {
  want_capture_ = true;
  frame();
  if (!file.empty() && !last_frame_.empty()) write_image_atomically(file, last_frame_);
  return last_frame_;
}

int run_gui(const GuiOptions& options) {
  GuiApp app(options);
  while (app.frame()) {
  }
  return 0;
}

}  // namespace loupe::ui
