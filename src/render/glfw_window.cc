#include "render/glfw_window.h"

#include <mutex>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "render/gl.h"
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

namespace loupe {
namespace {

std::string& last_glfw_error() {
  static std::string error;
  return error;
}

void on_glfw_error(int code, const char* description) {
  last_glfw_error() = std::string(description) + " (GLFW error " + std::to_string(code) + ")";
}

// glfwInit once per process; glfwTerminate is left to process exit because other windows may live.
void init_glfw() {
  static std::once_flag once;
  static bool ok = false;
  std::call_once(once, [] {
    glfwSetErrorCallback(on_glfw_error);
    ok = glfwInit() == GLFW_TRUE;
  });
  if (!ok) throw Error("no OpenGL window: glfwInit failed: " + last_glfw_error());
}

}  // namespace

std::unique_ptr<GlfwWindow> GlfwWindow::create(int width, int height, const std::string& title,
                                               bool visible) {
  init_glfw();
  glfwDefaultWindowHints();
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
  GLFWwindow* window = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
  if (window == nullptr) {
    throw Error("no OpenGL window (OpenGL 4.5 core, " + std::to_string(width) + "x" +
                std::to_string(height) + "): " + last_glfw_error());
  }
  std::unique_ptr<GlfwWindow> w(new GlfwWindow());
  w->window_ = window;
  w->make_current();
  glfwSwapInterval(0);
  w->description_ = "GLFW window: " + current_gl_renderer();
  return w;
}

GlfwWindow::~GlfwWindow() {
  if (window_ != nullptr) {
    glfwMakeContextCurrent(window_);
    if (texture_ != 0) glDeleteTextures(1, &texture_);
    if (read_fbo_ != 0) glDeleteFramebuffers(1, &read_fbo_);
    glfwDestroyWindow(window_);
  }
}

void GlfwWindow::make_current() { glfwMakeContextCurrent(window_); }
bool GlfwWindow::should_close() const { return glfwWindowShouldClose(window_) == GLFW_TRUE; }
void GlfwWindow::poll_events() { glfwPollEvents(); }
void GlfwWindow::swap_buffers() { glfwSwapBuffers(window_); }

cv::Size GlfwWindow::framebuffer_size() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_, &w, &h);
  return {w, h};
}

void GlfwWindow::present(const cv::Mat& image) {
  make_current();
  cv::Mat rgba;
  if (image.channels() == 1) {
    cv::cvtColor(image, rgba, cv::COLOR_GRAY2RGBA);
  } else if (image.channels() == 3) {
    cv::cvtColor(image, rgba, cv::COLOR_BGR2RGBA);
  } else {
    cv::cvtColor(image, rgba, cv::COLOR_BGRA2RGBA);
  }
  if (rgba.depth() != CV_8U) throw Error("GlfwWindow::present: expected an 8-bit image");
  if (texture_ == 0) glGenTextures(1, &texture_);
  if (read_fbo_ == 0) glGenFramebuffers(1, &read_fbo_);
  glBindTexture(GL_TEXTURE_2D, texture_);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, static_cast<GLint>(rgba.step / 4));
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, rgba.cols, rgba.rows, 0, GL_RGBA, GL_UNSIGNED_BYTE,
               rgba.data);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, read_fbo_);
  glFramebufferTexture2D(GL_READ_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, texture_, 0);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  const cv::Size fb = framebuffer_size();
  glViewport(0, 0, fb.width, fb.height);
  glClearColor(0, 0, 0, 1);
  glClear(GL_COLOR_BUFFER_BIT);
  // Image row 0 is the top: flip while blitting into GL's bottom-up window.
  glBlitFramebuffer(0, 0, rgba.cols, rgba.rows, 0, fb.height, fb.width, 0, GL_COLOR_BUFFER_BIT,
                    GL_LINEAR);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  gl_check("GlfwWindow::present");
}

cv::Mat GlfwWindow::read_back_buffer() const {
  const cv::Size fb = framebuffer_size();
  cv::Mat rgba(fb, CV_8UC4);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  glReadBuffer(GL_BACK);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, fb.width, fb.height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
  gl_check("GlfwWindow::read_back_buffer");
  cv::Mat bgr;
  cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
  cv::flip(bgr, bgr, 0);
  return bgr;
}

}  // namespace loupe
