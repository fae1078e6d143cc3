#include "ui/view_textures.h"

#include "render/gl.h"

namespace loupe::ui {
namespace {

void upload(unsigned int& texture, const cv::Mat& image) {
  if (texture == 0) glGenTextures(1, &texture);
  glBindTexture(GL_TEXTURE_2D, texture);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  // The worker already sampled the image to the view (nearest pixel when magnified): keep it.
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, static_cast<GLint>(image.step / image.elemSize()));
  if (image.channels() == 1) {
    glTexImage2D(GL_TEXTURE_2D, 0, GL_R8, image.cols, image.rows, 0, GL_RED, GL_UNSIGNED_BYTE, image.data);
    const GLint grey[4] = {GL_RED, GL_RED, GL_RED, GL_ONE};
    glTexParameteriv(GL_TEXTURE_2D, GL_TEXTURE_SWIZZLE_RGBA, grey);
  } else {
    const GLenum format = image.channels() == 4 ? GL_BGRA : GL_BGR;
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, image.cols, image.rows, 0, format, GL_UNSIGNED_BYTE, image.data);
    const GLint rgba[4] = {GL_RED, GL_GREEN, GL_BLUE, image.channels() == 4 ? GL_ALPHA : GL_ONE};
    glTexParameteriv(GL_TEXTURE_2D, GL_TEXTURE_SWIZZLE_RGBA, rgba);
  }
  glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  glBindTexture(GL_TEXTURE_2D, 0);
}

}  // namespace

ViewTextures::~ViewTextures() {
  for (auto& [camera, t] : textures_) {
    if (t.image != 0) glDeleteTextures(1, &t.image);
    if (t.overlay != 0) glDeleteTextures(1, &t.overlay);
  }
}

const ViewTexture& ViewTextures::update(const std::string& camera,
                                        const std::shared_ptr<const assembly::ViewImage>& view) {
  ViewTexture& t = textures_[camera];
  if (!view || view == t.view) return t;
  upload(t.image, view->image);
  if (!view->overlay.empty()) upload(t.overlay, view->overlay);
  t.view = view;
  gl_check("ui: view texture upload");
  return t;
}

}  // namespace loupe::ui
