#pragma once
// What a camera view of the workstation shows: a window onto the camera's image (the part in view,
// in image pixels) at the view's size on the screen. The worker reduces each frame to it, so the UI
// uploads a view-sized texture, never a 5 MP one, and renders the AR overlay through the same
// window (camera_in_view) so that overlay and image line up pixel for pixel.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "core/camera.h"

namespace loupe::assembly {

struct ViewWindow {
  cv::Rect image_rect;  // in image pixels (integer pixel edges), inside the image
  cv::Size view_size;   // pixels of the reduced image

  // The whole image of `image_size` fitted into at most `max_view` (aspect kept).
  static ViewWindow whole(cv::Size image_size, cv::Size max_view);
  double scale_x() const { return double(view_size.width) / image_rect.width; }
  double scale_y() const { return double(view_size.height) / image_rect.height; }
  // OpenCV pixel coordinates (centre of pixel (0,0) at (0,0)) from the image to the view, and back.
  Eigen::Vector2d to_view(const Eigen::Vector2d& image_px) const;
  Eigen::Vector2d to_image(const Eigen::Vector2d& view_px) const;
  bool operator==(const ViewWindow& o) const { return image_rect == o.image_rect && view_size == o.view_size; }
};

// Clamps a requested window to an image of `image_size` (at least 1 x 1 pixels of image, a view of
// at least 1 x 1); the view size is kept.
ViewWindow clamp_view_window(const ViewWindow& window, cv::Size image_size);

// The image's window resized to the view: averaged (INTER_AREA) where it shrinks, nearest pixel
// where it magnifies (an operator zoomed in wants to see the pixels). Throws for an empty image.
cv::Mat reduce_to_view(const cv::Mat& image, const ViewWindow& window);

// The camera whose image is the view: intrinsics cropped and scaled to the window, same pose.
Camera camera_in_view(const Camera& camera, const ViewWindow& window);

}  // namespace loupe::assembly
