#pragma once
// The GL textures of the camera views: each new ViewImage (already at the view's size) is uploaded
// once, the image and its overlay layer as two textures, on the UI thread's context.
#include <map>
#include <memory>
#include <string>

#include "assembly/workstation.h"

namespace loupe::ui {

struct ViewTexture {
  unsigned int image = 0, overlay = 0;  // GL texture names (0: none)
  std::shared_ptr<const assembly::ViewImage> view;  // what they hold
};

class ViewTextures {
 public:
  ViewTextures() = default;
  ~ViewTextures();
  ViewTextures(const ViewTextures&) = delete;
  ViewTextures& operator=(const ViewTextures&) = delete;

  // Uploads `view` unless it is what the camera's textures already hold.
  const ViewTexture& update(const std::string& camera, const std::shared_ptr<const assembly::ViewImage>& view);

 private:
  std::map<std::string, ViewTexture> textures_;
};

}  // namespace loupe::ui
