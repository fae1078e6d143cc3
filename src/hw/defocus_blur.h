#pragma once
// Depth-of-field blur of a grey radiance image with a per-pixel circle of confusion.
//
// Method (layered, after Kraus & Strengert's pyramidal DoF): the signed CoC (negative in front of
// the focal plane, positive behind it; monotonic in depth) is quantised into levels whose blur
// sigmas grow geometrically; every part pixel belongs to the two levels around its CoC with tent
// weights, so the blur varies smoothly. The layers are composited back to front over the (uniform)
// background: layer k's premultiplied radiance and coverage are blurred with its Gaussian and laid
// over what lies behind. Pixels of nearer layers count as layer k continued behind them (its
// radiance extrapolated by normalised convolution, fading out beyond the reach of the widest
// blur in front of it), so a surface cut into two layers has no seam and a sharp part in front of a blurred one does not bleed into
// it, while a blurred part in front spreads over its sharp surroundings as a real lens does.
// A layer whose blur is wide (sigma >= 3 px) is worked entirely on cells of 2^j x 2^j pixels,
// accumulated straight from the frame over the columns it touches (the widest from per-bin sums
// over cells of 16 x 16 pixels made once per frame), and interpolated back only where it is
// non-zero while it is composited; narrow ones run at full resolution within their bounding box.
// The continuation's fill (its normalised convolution) runs on reduced cells too, summed as the
// layer's shares are made and read back row by row where it is used.
//
// The kernel is a Gaussian with sigma = CoC diameter / 4 (the second moment of the uniform disc
// of geometric optics), combined in quadrature with the in-focus PSF sigma (diffraction).
#include <opencv2/core.hpp>

namespace loupe::hw {

struct DefocusBlurOptions {
  double in_focus_sigma_px = 0.0;  // PSF at best focus (diffraction, aberrations)
  double level_ratio = 1.5;        // successive level sigmas grow by at least this factor ...
  double level_step_px = 0.5;      // ... and at least this much
  double min_sigma_px = 0.25;      // below this a level is left unblurred
  // How far (in levels) a nearer pixel may lie and still count as the same surface as a layer
  // continued behind it: its nearer layers then take the continuation's place instead of hiding
  // it, and what is left of it off the parts is dropped. Farther: a depth jump, a nearer part
  // over this one, which hides it. -1: every nearer pixel is a jump (the blur of before, whose
  // silhouettes lay about half a sigma outwards).
  int same_surface_levels = -1;
  void check() const;
};

// radiance: CV_32FC1; signed_coc_px: CV_32FC1 CoC diameters in pixels (sign: behind the focal
// plane positive), read only where part_mask (CV_8UC1) is non-zero; elsewhere the image shows a
// uniform background of radiance `background`. coverage (CV_32FC1 in [0, 1], optional): the
// fraction of each part pixel the parts cover (render/renderer.h); a pixel a silhouette crosses
// then shows part and background in proportion, so the edge keeps its sub-pixel position. Empty:
// every part pixel is covered whole. Returns the blurred CV_32FC1 radiance.
cv::Mat defocus_blur(const cv::Mat& radiance, const cv::Mat& signed_coc_px, const cv::Mat& part_mask,
                     float background, const DefocusBlurOptions& options, const cv::Mat& coverage = cv::Mat());
// The same into `out` (not one of the inputs), reusing its memory where the size matches.
void defocus_blur(const cv::Mat& radiance, const cv::Mat& signed_coc_px, const cv::Mat& part_mask, float background,
                  const DefocusBlurOptions& options, const cv::Mat& coverage, cv::Mat& out);

// Gaussian sigma (px) of the blur a pixel of CoC diameter `coc_px` gets.
double defocus_sigma_px(double coc_px, double in_focus_sigma_px);

}  // namespace loupe::hw
