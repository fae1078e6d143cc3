#pragma once
// One camera's view in the window: the newest frame at the view's size with the AR overlay over
// it, zoom with the wheel about the cursor (from fitting the whole image down to 8 screen pixels
// per image pixel), pan by dragging, and the pixel under the cursor (u, v in OpenCV's convention)
// with its grey value.
#include <optional>
#include <string>

#include "assembly/workstation.h"
#include "ui/view_textures.h"
#include "ui/widget_rects.h"

namespace loupe::ui {

struct PixelReadout {
  std::string camera;
  int u = 0, v = 0;
  int grey = -1;  // -1: no frame yet
};

class CameraView {
 public:
  static constexpr float kMaxZoom = 8.0f;  // screen px per image px

  explicit CameraView(std::string camera) : camera_(std::move(camera)) {}
  const std::string& camera() const { return camera_; }

  // Draws into a child region of `size` at the cursor; returns the readout when hovered.
  std::optional<PixelReadout> draw(assembly::Workstation& ws, const assembly::WorkstationState& state,
                                   ViewTextures& textures, WidgetRects& rects, float overlay_opacity, float width,
                                   float height);

 private:
  std::string camera_;
  float zoom_ = 0;       // 0: fit at the next draw
  float fitted_ = 0;     // the fit zoom of the last draw
  double centre_u_ = 0, centre_v_ = 0;  // pixel-edge coordinates of the view's centre
};

}  // namespace loupe::ui
