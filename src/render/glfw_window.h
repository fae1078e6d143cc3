#pragma once
// An OpenGL 4.5 core context with a window (GLFW). The renderer draws into its own framebuffers
// on it exactly as on EGL; present() shows an image in the window.
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "render/gl_context.h"

struct GLFWwindow;

namespace loupe {

class GlfwWindow : public GlContext {
 public:
  // Throws loupe::Error when there is no display or no OpenGL 4.5 core (message says which).
  static std::unique_ptr<GlfwWindow> create(int width, int height, const std::string& title,
                                            bool visible = true);
  ~GlfwWindow() override;
  GlfwWindow(const GlfwWindow&) = delete;
  GlfwWindow& operator=(const GlfwWindow&) = delete;

  void make_current() override;
  std::string description() const override { return description_; }

  GLFWwindow* handle() const { return window_; }
  bool should_close() const;
  void poll_events();
  void swap_buffers();
  // Draws a BGR or grey image (OpenCV convention, row 0 at the top) scaled to the window.
  void present(const cv::Mat& image);
  // Reads the window's back buffer as BGR (after drawing, before swap_buffers).
  cv::Mat read_back_buffer() const;
  cv::Size framebuffer_size() const;

 private:
  GlfwWindow() = default;
  GLFWwindow* window_ = nullptr;
  std::string description_;
  unsigned int texture_ = 0;
  unsigned int read_fbo_ = 0;
};

}  // namespace loupe
