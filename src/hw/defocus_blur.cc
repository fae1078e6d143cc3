#include "hw/defocus_blur.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace loupe::hw {
namespace {

// A Gaussian of sigma (px) from src into dst (same size; may be a view). Wide ones run on the
// image reduced by f = 2^j (area down, linear up; together they add about (f/2)^2 of variance,
// which the coarse kernel leaves out).
void smooth(const cv::Mat& src, cv::Mat& dst, double sigma) {
  if (sigma < 0.25) {
    src.copyTo(dst);
    return;
  }
  int f = 1;
  while (sigma / (2 * f) >= 1.5) f *= 2;
  if (f == 1) {
    const int k = 2 * static_cast<int>(std::ceil(3.0 * sigma)) + 1;
    cv::GaussianBlur(src, dst, cv::Size(k, k), sigma, sigma, cv::BORDER_REPLICATE);
    return;
  }
  thread_local cv::Mat small, blurred;
  cv::resize(src, small, cv::Size((src.cols + f - 1) / f, (src.rows + f - 1) / f), 0, 0, cv::INTER_AREA);
  const double s = std::sqrt(std::max(sigma * sigma / (f * f) - 0.25, 0.01));
  const int k = 2 * static_cast<int>(std::ceil(3.0 * s)) + 1;
  cv::GaussianBlur(small, blurred, cv::Size(k, k), s, s, cv::BORDER_REPLICATE);
  cv::resize(blurred, dst, dst.size(), 0, 0, cv::INTER_LINEAR);
}

// Full-frame work images, kept between calls: fresh 20 MB buffers per layer cost more in page
// faults than the blur itself.
struct Workspace {
  cv::Mat m, n, ml, a, p, d, dl, ba, bp, weight, bin;
  void ensure(cv::Size size) {
    for (cv::Mat* x : {&m, &n, &ml, &a, &p, &d, &dl, &ba, &bp, &weight}) x->create(size, CV_32FC1);
    bin.create(size, CV_16SC1);
  }
};

// Signed CoC levels, descending (far to near): 0 and +-c_i where the blur sigmas of successive
// levels grow by level_ratio or level_step_px, whichever is more.
std::vector<float> make_levels(float coc_min, float coc_max, const DefocusBlurOptions& o) {
  std::vector<float> unsigned_levels{0.0f};
  const double s0 = o.in_focus_sigma_px;
  double sigma = s0;
  const float reach = std::max(std::abs(coc_min), std::abs(coc_max));
  while (unsigned_levels.back() < reach) {
    sigma = std::max({sigma * o.level_ratio, sigma + o.level_step_px, o.min_sigma_px});
    unsigned_levels.push_back(static_cast<float>(4.0 * std::sqrt(sigma * sigma - s0 * s0)));
  }
  std::vector<float> levels;
  for (std::size_t i = unsigned_levels.size(); i-- > 1;)
    if (unsigned_levels[i - 1] < coc_max) levels.push_back(unsigned_levels[i]);
  levels.push_back(0.0f);
  for (std::size_t i = 1; i < unsigned_levels.size(); ++i)
    if (-unsigned_levels[i - 1] > coc_min) levels.push_back(-unsigned_levels[i]);
  return levels;
}

}  // namespace

void DefocusBlurOptions::check() const {
  if (!(in_focus_sigma_px >= 0.0) || !std::isfinite(in_focus_sigma_px))
    throw Error("blur.in_focus_sigma_px: must be >= 0, got " + std::to_string(in_focus_sigma_px));
  if (!(level_ratio > 1.0) || !std::isfinite(level_ratio))
    throw Error("blur.level_ratio: must be > 1, got " + std::to_string(level_ratio));
  if (!(level_step_px > 0.0) || !std::isfinite(level_step_px))
    throw Error("blur.level_step_px: must be > 0, got " + std::to_string(level_step_px));
  if (!(min_sigma_px > 0.0) || !std::isfinite(min_sigma_px))
    throw Error("blur.min_sigma_px: must be > 0, got " + std::to_string(min_sigma_px));
}

double defocus_sigma_px(double coc_px, double in_focus_sigma_px) {
  return std::sqrt(coc_px * coc_px / 16.0 + in_focus_sigma_px * in_focus_sigma_px);
}

cv::Mat defocus_blur(const cv::Mat& radiance, const cv::Mat& signed_coc_px, const cv::Mat& part_mask,
                     float background, const DefocusBlurOptions& options) {
  options.check();
  LOUPE_CHECK(radiance.type() == CV_32FC1 && signed_coc_px.type() == CV_32FC1 &&
                  part_mask.type() == CV_8UC1 && radiance.size() == signed_coc_px.size() &&
                  radiance.size() == part_mask.size(),
              "defocus_blur: radiance/CoC CV_32FC1 and mask CV_8UC1 of one size");
  const int rows = radiance.rows, cols = radiance.cols;

  float coc_min = std::numeric_limits<float>::max(), coc_max = -coc_min;
  for (int r = 0; r < rows; ++r) {
    const float* c = signed_coc_px.ptr<float>(r);
    const std::uint8_t* m = part_mask.ptr<std::uint8_t>(r);
    for (int x = 0; x < cols; ++x)
      if (m[x]) coc_min = std::min(coc_min, c[x]), coc_max = std::max(coc_max, c[x]);
  }
  cv::Mat out(radiance.size(), CV_32FC1, cv::Scalar(background));
  if (coc_min > coc_max) return out;  // no part: the uniform background
  const std::vector<float> levels = make_levels(coc_min, coc_max, options);
  const int n_levels = static_cast<int>(levels.size());

  thread_local Workspace ws;
  ws.ensure(radiance.size());
  // Per pixel: the level just above its CoC (bin) and its tent weight towards that level.
  cv::Mat& bin = ws.bin;
  cv::Mat& weight = ws.weight;
  bin.setTo(-1);
  std::vector<cv::Rect> boxes(n_levels);
  std::vector<int> x0(n_levels, cols), x1(n_levels, -1), y0(n_levels, rows), y1(n_levels, -1);
  auto grow = [&](int k, int x, int y) {
    x0[k] = std::min(x0[k], x), x1[k] = std::max(x1[k], x);
    y0[k] = std::min(y0[k], y), y1[k] = std::max(y1[k], y);
  };
  for (int r = 0; r < rows; ++r) {
    const float* c = signed_coc_px.ptr<float>(r);
    const std::uint8_t* m = part_mask.ptr<std::uint8_t>(r);
    std::int16_t* b = bin.ptr<std::int16_t>(r);
    float* w = weight.ptr<float>(r);
    for (int x = 0; x < cols; ++x) {
      if (!m[x]) continue;
      int k = 0;
      while (k + 1 < n_levels && levels[k + 1] >= c[x]) ++k;
      if (k + 1 == n_levels) {  // at (or beyond) the nearest level
        b[x] = static_cast<std::int16_t>(k - 1 >= 0 ? k - 1 : 0);
        w[x] = k - 1 >= 0 ? 0.0f : 1.0f;
        if (k - 1 >= 0) grow(k - 1, x, r);
        grow(k, x, r);
        continue;
      }
      const float t = (c[x] - levels[k + 1]) / (levels[k] - levels[k + 1]);
      b[x] = static_cast<std::int16_t>(k);
      w[x] = std::clamp(t, 0.0f, 1.0f);
      grow(k, x, r);
      grow(k + 1, x, r);
    }
  }

  // The widest blur in front of each level: how far behind nearer parts a layer must be
  // continued to be seen through their blurred silhouettes.
  std::vector<double> nearer_sigma(n_levels, 0.0);
  for (int k = n_levels - 2; k >= 0; --k)
    nearer_sigma[k] = std::max(nearer_sigma[k + 1], x1[k + 1] < 0 ? 0.0 : defocus_sigma_px(levels[k + 1], options.in_focus_sigma_px));

  for (int k = 0; k < n_levels; ++k) {  // back to front
    if (x1[k] < 0) continue;
    const double sigma = defocus_sigma_px(levels[k], options.in_focus_sigma_px);
    const double sigma_fill = std::max({2.0 * sigma, 6.0, nearer_sigma[k]});  // >= 6: runs reduced
    const int margin = static_cast<int>(std::ceil(3.0 * sigma + 3.0 * sigma_fill)) + 1;
    const cv::Rect roi = cv::Rect(cv::Point(x0[k] - margin, y0[k] - margin),
                                  cv::Point(x1[k] + margin + 1, y1[k] + margin + 1)) &
                         cv::Rect(0, 0, cols, rows);
    // m: membership in layer k; n: coverage by nearer layers (which hide layer k's continuation).
    cv::Mat m = ws.m(roi), n = ws.n(roi), ml = ws.ml(roi);
    bool any_nearer = false;
    for (int r = 0; r < roi.height; ++r) {
      const std::int16_t* b = bin.ptr<std::int16_t>(r + roi.y) + roi.x;
      const float* w = weight.ptr<float>(r + roi.y) + roi.x;
      const float* l = radiance.ptr<float>(r + roi.y) + roi.x;
      float* pm = m.ptr<float>(r);
      float* pn = n.ptr<float>(r);
      float* pl = ml.ptr<float>(r);
      for (int x = 0; x < roi.width; ++x) {
        float mk = 0.0f, nk = 0.0f;
        if (b[x] >= 0) {
          if (b[x] == k) {
            mk = w[x], nk = 1.0f - w[x];
          } else if (b[x] + 1 == k) {
            mk = 1.0f - w[x];
          } else if (b[x] > k) {
            nk = 1.0f;
          }
        }
        pm[x] = mk, pn[x] = nk, pl[x] = mk * l[x];
        any_nearer |= nk > 0.0f;
      }
    }
    cv::Mat a = m, p = ml;
    if (any_nearer) {
      // Layer k continued behind the nearer pixels, fading out where it is far away.
      cv::Mat d = ws.d(roi), dl = ws.dl(roi);
      smooth(m, d, sigma_fill);
      smooth(ml, dl, sigma_fill);
      a = ws.a(roi), p = ws.p(roi);
      for (int r = 0; r < roi.height; ++r) {
        const float *pm = m.ptr<float>(r), *pn = n.ptr<float>(r), *pl = ml.ptr<float>(r);
        const float *pd = d.ptr<float>(r), *pdl = dl.ptr<float>(r);
        float *pa = a.ptr<float>(r), *pp = p.ptr<float>(r);
        for (int x = 0; x < roi.width; ++x) {
          const float ext = pn[x] * std::min(50.0f * pd[x], 1.0f);
          const float fill = pd[x] > 1e-6f ? pdl[x] / pd[x] : 0.0f;
          pa[x] = pm[x] + ext;
          pp[x] = pl[x] + ext * fill;
        }
      }
    }
    cv::Mat blurred_a = a, blurred_p = p;
    if (sigma >= options.min_sigma_px) {
      blurred_a = ws.ba(roi), blurred_p = ws.bp(roi);
      smooth(a, blurred_a, sigma);
      smooth(p, blurred_p, sigma);
    }
    for (int r = 0; r < roi.height; ++r) {
      const float *pa = blurred_a.ptr<float>(r), *pp = blurred_p.ptr<float>(r);
      float* o = out.ptr<float>(r + roi.y) + roi.x;
      for (int x = 0; x < roi.width; ++x) o[x] = pp[x] + (1.0f - std::min(pa[x], 1.0f)) * o[x];
    }
  }
  return out;
}

}  // namespace loupe::hw
