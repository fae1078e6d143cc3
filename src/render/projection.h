#pragma once
// The one function that turns a camera's intrinsics into an OpenGL clip-space matrix.
//
// The matrix acts on OpenCV camera coordinates (x right, y down, z forward, mm) and is built so a
// rendered point lands where Camera::project (and cv::projectPoints) puts it, principal point
// and skew included. Two conventions meet here:
//  - half pixel: OpenCV puts the centre of pixel (0,0) at (0,0); GL window coordinates put it
//    at (0.5, 0.5), so ndc = 2 (u + 0.5) / width - 1;
//  - rows: image row v is GL framebuffer row v (ndc y grows with v, no flip). glReadPixels
//    returns GL row 0 first, so the read-back buffer is already in OpenCV row order. The
//    mirror this puts into screen space reverses triangle winding, so culling stays off.
// Depth: pinhole maps z in [near, far] to ndc [-1, 1] perspectively; telecentric linearly.
// Lens distortion is not a projective map: it is applied afterwards (distortion_warp.h).
#include <Eigen/Core>

#include "core/camera.h"

namespace loupe {

Eigen::Matrix4d clip_from_cam(const Camera& camera);

// Where clip_from_cam sends a camera-frame point, as an OpenCV pixel (for tests and overlays).
Eigen::Vector2d pixel_from_clip(const Eigen::Vector4d& clip, int width, int height);

}  // namespace loupe
