#pragma once
// `loupe gui`: the window (GLFW, OpenGL 4.5 core, Dear ImGui) around the workstation model. The
// app runs frame by frame so that a test can drive it (input_driver.h), wait on the model, and
// take screenshots, in the same process.
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "assembly/workstation.h"
#include "render/glfw_window.h"
#include "ui/input_driver.h"
#include "ui/workstation_window.h"

namespace loupe::ui {

struct GuiOptions {
  assembly::WorkstationOptions workstation;
  int width = 1600, height = 1000;
  bool visible = true;
  // The UI thread sleeps the rest of each frame. On llvmpipe a frame of this window costs about
  // 20 ms of Mesa's rasteriser and the X server (bench/gui_frame_bench.cc): 30 Hz leaves the
  // other core to the worker that forms the camera images.
  double max_fps = 30.0;
  std::string wizard_camera;  // open the calibration wizard on this camera at the start
};

// Throws loupe::Error naming DISPLAY and xvfb-run when there is no display to open a window on.
void require_display();

class GuiApp {
 public:
  // Opens the window and starts the workstation (the bench opens on its worker). Throws
  // loupe::Error when there is no display or no OpenGL window.
  explicit GuiApp(GuiOptions options);
  ~GuiApp();

  // One UI frame: events, input driver, draw, swap. False once the window was asked to close.
  bool frame();
  // Frames until `done()` holds or `timeout_s` passes; true when it held.
  bool run_until(const std::function<bool()>& done, double timeout_s);
  // The window as drawn by the last frame (BGR), written atomically to `file` when given.
  cv::Mat screenshot(const std::filesystem::path& file = {});

  assembly::Workstation& workstation() { return *workstation_; }
  WorkstationWindow& window() { return *ui_; }
  InputDriver& driver() { return driver_; }

 private:
  GuiOptions options_;
  std::unique_ptr<GlfwWindow> window_;
  std::unique_ptr<assembly::Workstation> workstation_;
  std::unique_ptr<WorkstationWindow> ui_;
  InputDriver driver_;
  cv::Mat last_frame_;
  bool want_capture_ = false;
};

// The interactive loop until the window closes. Returns the exit code.
int run_gui(const GuiOptions& options);

}  // namespace loupe::ui
