#include "hw/defocus_blur.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace loupe::hw {
namespace {

// The power of two by which an image is reduced before a Gaussian of sigma (px) runs on it.
int reduction(double sigma) {
  int f = 1;
  while (sigma / (2 * f) >= 1.5) f *= 2;
  return f;
}
int log2_of(int power_of_two) {
  int s = 0;
  while ((1 << s) < power_of_two) ++s;
  return s;
}

// A Gaussian of sigma (px) from src into dst (same size; may be a view). Wide ones run on the
// image reduced by f = 2^j (area down, linear up; together they add about (f/2)^2 of variance,
// which the coarse kernel leaves out).
void smooth(const cv::Mat& src, cv::Mat& dst, double sigma) {
  if (sigma < 0.25) {
    src.copyTo(dst);
    return;
  }
  const int f = reduction(sigma);
  if (f == 1) {
    const int k = 2 * static_cast<int>(std::ceil(3.0 * sigma)) + 1;
    // Isolated: src may be a view, and what lies around it in its parent is not part of it.
    cv::GaussianBlur(src, dst, cv::Size(k, k), sigma, sigma, cv::BORDER_REPLICATE | cv::BORDER_ISOLATED);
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
  cv::Mat a, p, ba, bp, weight, bin, ones;
  void ensure(cv::Size size) {
    for (cv::Mat* x : {&a, &p, &ba, &bp, &weight}) x->create(size, CV_32FC1);
    bin.create(size, CV_16SC1);
  }
  const cv::Mat& ones_of(cv::Size size) {
    if (ones.size() != size) ones = cv::Mat(size, CV_32FC1, cv::Scalar(1.0f));
    return ones;
  }
};

// The frame in tiles of kTile x kTile pixels, each with the lowest and highest bin of its part
// pixels: a tile holds members of level k only if lo <= k <= hi + 1, and pixels nearer than k only
// if hi >= k. A layer near focus covers a few per cent of the frame; its work is done only on the
// tiles where it can show.
constexpr int kTileShift = 5, kTile = 1 << kTileShift;
struct TileBins {
  int cols = 0, rows = 0;
  std::vector<std::int16_t> lo, hi;
  void reset(cv::Size frame) {
    cols = (frame.width + kTile - 1) >> kTileShift, rows = (frame.height + kTile - 1) >> kTileShift;
    lo.assign(static_cast<std::size_t>(cols) * rows, std::numeric_limits<std::int16_t>::max());
    hi.assign(lo.size(), -1);
  }
  void add(int x, int y, std::int16_t b) {
    const std::size_t i = static_cast<std::size_t>(y >> kTileShift) * cols + (x >> kTileShift);
    lo[i] = std::min(lo[i], b), hi[i] = std::max(hi[i], b);
  }
  bool may_hold_members(std::size_t i, int k) const { return hi[i] >= 0 && lo[i] <= k && k <= hi[i] + 1; }
  bool may_hold_nearer(std::size_t i, int k) const { return hi[i] >= k; }
};

// Bilinear sampling of a cell image (cells of f x f pixels, the first at cell gx0 of the frame) at
// the pixels x0 .. x0 + n - 1: pixel x lies at cell coordinate (x + 0.5) / f - 0.5, clamped.
struct CellSampling {
  std::vector<int> index;
  std::vector<float> frac;
  CellSampling(int x0, int n, int f, int g0, int cells) : index(static_cast<std::size_t>(n)), frac(index.size()) {
    for (int i = 0; i < n; ++i) {
      const float u = std::clamp((static_cast<float>(x0 + i) + 0.5f) / static_cast<float>(f) - 0.5f -
                                     static_cast<float>(g0), 0.0f, static_cast<float>(cells - 1));
      const int c = std::min(static_cast<int>(u), std::max(cells - 2, 0));
      index[i] = c, frac[i] = cells > 1 ? u - static_cast<float>(c) : 0.0f;
    }
  }
};

// Per row of the frame, the columns [x0, x1] a layer's work needs (x1 < x0: none).
struct Span {
  int x0 = std::numeric_limits<int>::max(), x1 = -1;
  void add(int x) { x0 = std::min(x0, x), x1 = std::max(x1, x); }
  void add(const Span& s) { x0 = std::min(x0, s.x0), x1 = std::max(x1, s.x1); }
};

struct LayerInput {
  const cv::Mat& radiance;
  const cv::Mat& bin;
  const cv::Mat& weight;
  const cv::Mat& coverage;
  const TileBins& tiles;
};

// Coverage of the frame in cells of 2 x 2 pixels, by depth: all of it (every part pixel's
// coverage) and the part of it in the levels composited so far. A pixel's memberships of the
// levels in front of k add up to its coverage less its memberships of levels 0..k, so a layer's
// nearer coverage is `all - behind` once its own members are added, without a pass over the
// (many) nearer pixels.
struct CoverageByDepth {
  cv::Mat all, behind;  // CV_32FC1, ceil(rows / 2) x ceil(cols / 2)
  void add_members(const LayerInput& in, int k, const std::vector<Span>& member_spans, int fs = 0, int gx0 = 0,
                   int gy0 = 0, cv::Mat* M = nullptr, cv::Mat* ML = nullptr);
};

// Pixel x's membership of level k (coverage-weighted; 0 if it is not a member).
inline float membership(const std::int16_t* b, const float* w, const float* c, int x, int k) {
  if (b[x] == k) return w[x] * c[x];
  if (b[x] >= 0 && b[x] + 1 == k) return (1.0f - w[x]) * c[x];
  return 0.0f;
}

// One pass over layer k's members: their coverage joins `behind` (2 x 2 cells) and, with M and
// ML given, their membership and membership * radiance are summed into cells of f = 2^fs pixels
// (the first at cell gx0, gy0 of the frame).
void CoverageByDepth::add_members(const LayerInput& in, int k, const std::vector<Span>& member_spans, int fs,
                                  int gx0, int gy0, cv::Mat* M, cv::Mat* ML) {
  for (int y = 0; y < in.bin.rows; ++y) {
    const Span& s = member_spans[y];
    if (s.x1 < s.x0) continue;
    const std::int16_t* b = in.bin.ptr<std::int16_t>(y);
    const float* w = in.weight.ptr<float>(y);
    const float* c = in.coverage.ptr<float>(y);
    const float* l = in.radiance.ptr<float>(y);
    float* h = behind.ptr<float>(y >> 1);
    if (M == nullptr) {
      for (int x = s.x0; x <= s.x1; ++x) h[x >> 1] += membership(b, w, c, x, k);
      continue;
    }
    float* pm = M->ptr<float>((y >> fs) - gy0);
    float* pl = ML->ptr<float>((y >> fs) - gy0);
    for (int x = s.x0; x <= s.x1; ++x) {
      const float mk = membership(b, w, c, x, k);
      h[x >> 1] += mk;
      pm[(x >> fs) - gx0] += mk, pl[(x >> fs) - gx0] += mk * l[x];
    }
  }
}

// Layer k when its blur runs reduced by f: its membership m, the nearer coverage n and m * radiance
// are averaged into cells of f x f pixels (aligned to the frame; m from its members, n from the
// coverage by depth), the continuation behind nearer parts and both blurs run on the cells, and
// the result is interpolated bilinearly while it is composited over `out`, only where it is
// non-zero. The fill's weight and ratio vary over a scale >= 6 f, so taking them per cell rather
// than per pixel changes nothing visible.
void coarse_layer(const LayerInput& in, CoverageByDepth& depth, int k, double sigma, double sigma_fill,
                  int f, const cv::Rect& roi, const std::vector<Span>& member_spans, cv::Mat& out) {
  const int rows = out.rows, cols = out.cols, fs = log2_of(f);
  const int gx0 = roi.x / f, gy0 = roi.y / f;
  const int cw = (roi.x + roi.width + f - 1) / f - gx0, ch = (roi.y + roi.height + f - 1) / f - gy0;
  const int px0 = gx0 * f, py0 = gy0 * f;
  const int px1 = std::min((gx0 + cw) * f, cols), py1 = std::min((gy0 + ch) * f, rows);
  thread_local cv::Mat M, N, ML, D, DL, A, P, BA, BP;
  for (cv::Mat* x : {&M, &N, &ML}) x->create(ch, cw, CV_32FC1), x->setTo(0);
  depth.add_members(in, k, member_spans, fs, gx0, gy0, &M, &ML);
  // Nearer coverage: the 2 x 2 cells' `all - behind`, summed into cells of f x f (f >= 2, even).
  const int h = f / 2, x2_end = (px1 + 1) / 2;
  for (int y2 = py0 / 2; y2 < (py1 + 1) / 2; ++y2) {
    const float* all = depth.all.ptr<float>(y2);
    const float* behind = depth.behind.ptr<float>(y2);
    float* pn = N.ptr<float>((y2 >> (fs - 1)) - gy0);
    for (int c = 0; c < cw; ++c) {
      float sum = 0.0f;
      for (int x2 = (gx0 + c) * h, e = std::min(x2 + h, x2_end); x2 < e; ++x2) sum += all[x2] - behind[x2];
      pn[c] += sum;
    }
  }
  bool any_nearer = false;
  for (int cy = 0; cy < ch; ++cy) {
    const float inv_h = 1.0f / static_cast<float>(std::min((gy0 + cy + 1) * f, rows) - (gy0 + cy) * f);
    float *pm = M.ptr<float>(cy), *pn = N.ptr<float>(cy), *pl = ML.ptr<float>(cy);
    for (int c = 0; c < cw; ++c) {
      const float inv = inv_h / static_cast<float>(std::min((gx0 + c + 1) * f, cols) - (gx0 + c) * f);
      pm[c] *= inv, pl[c] *= inv;
      pn[c] = pn[c] * inv > 1e-5f ? pn[c] * inv : 0.0f;  // `all - behind` rounds to +-1e-7 where none is nearer
      any_nearer |= pn[c] > 0.0f;
    }
  }
  const double fc = static_cast<double>(f);
  cv::Mat a = M, p = ML;
  if (any_nearer) {
    D.create(ch, cw, CV_32FC1), DL.create(ch, cw, CV_32FC1);
    const double s_fill = std::sqrt(std::max(sigma_fill * sigma_fill / (fc * fc) - 0.25, 0.01));
    smooth(M, D, s_fill);
    smooth(ML, DL, s_fill);
    A.create(ch, cw, CV_32FC1), P.create(ch, cw, CV_32FC1);
    for (int cy = 0; cy < ch; ++cy) {
      const float *pm = M.ptr<float>(cy), *pn = N.ptr<float>(cy), *pl = ML.ptr<float>(cy);
      const float *pd = D.ptr<float>(cy), *pdl = DL.ptr<float>(cy);
      float *pa = A.ptr<float>(cy), *pp = P.ptr<float>(cy);
      for (int c = 0; c < cw; ++c) {
        const float ext = pn[c] * std::min(50.0f * pd[c], 1.0f);
        const float fill = pd[c] > 1e-6f ? pdl[c] / pd[c] : 0.0f;
        pa[c] = pm[c] + ext;
        pp[c] = pl[c] + ext * fill;
      }
    }
    a = A, p = P;
  }
  const double s = std::sqrt(std::max(sigma * sigma / (fc * fc) - 0.25, 0.01));
  const int ksize = 2 * static_cast<int>(std::ceil(3.0 * s)) + 1;
  cv::GaussianBlur(a, BA, cv::Size(ksize, ksize), s, s, cv::BORDER_REPLICATE);
  cv::GaussianBlur(p, BP, cv::Size(ksize, ksize), s, s, cv::BORDER_REPLICATE);

  // Composite: pixel x lies at cell coordinate (x + 0.5) / f - 0.5 (clamped at the ends).
  std::vector<int> xi(static_cast<std::size_t>(px1 - px0));
  std::vector<float> xt(xi.size());
  for (int x = px0; x < px1; ++x) {
    const float u = std::clamp((static_cast<float>(x) + 0.5f) / static_cast<float>(f) - 0.5f -
                                   static_cast<float>(gx0), 0.0f, static_cast<float>(cw - 1));
    const int i = std::min(static_cast<int>(u), std::max(cw - 2, 0));
    xi[x - px0] = i, xt[x - px0] = cw > 1 ? u - static_cast<float>(i) : 0.0f;
  }
  std::vector<float> ra(cw + 1), rp(cw + 1);
  for (int y = py0; y < py1; ++y) {
    const float v = std::clamp((static_cast<float>(y) + 0.5f) / static_cast<float>(f) - 0.5f -
                                   static_cast<float>(gy0), 0.0f, static_cast<float>(ch - 1));
    const int j = std::min(static_cast<int>(v), std::max(ch - 2, 0));
    const float t = ch > 1 ? v - static_cast<float>(j) : 0.0f;
    const int j1 = std::min(j + 1, ch - 1);
    const float *a0 = BA.ptr<float>(j), *a1 = BA.ptr<float>(j1), *p0 = BP.ptr<float>(j), *p1 = BP.ptr<float>(j1);
    int c0 = cw, c1 = -1;
    for (int c = 0; c < cw; ++c) {
      ra[c] = a0[c] + t * (a1[c] - a0[c]);
      rp[c] = p0[c] + t * (p1[c] - p0[c]);
      if (ra[c] != 0.0f || rp[c] != 0.0f) c0 = std::min(c0, c), c1 = c;
    }
    if (c1 < 0) continue;
    ra[cw] = ra[cw - 1], rp[cw] = rp[cw - 1];
    const int xa = std::max(px0, (gx0 + c0 - 1) * f), xb = std::min(px1, (gx0 + c1 + 2) * f);
    float* o = out.ptr<float>(y);
    for (int x = xa; x < xb; ++x) {
      const int i = xi[x - px0];
      const float tx = xt[x - px0];
      const float ax = ra[i] + tx * (ra[i + 1] - ra[i]);
      const float pxv = rp[i] + tx * (rp[i + 1] - rp[i]);
      o[x] = pxv + (1.0f - std::min(ax, 1.0f)) * o[x];
    }
  }
}


// Layer k when its blur runs at full resolution. Its continuation behind nearer parts (the fill)
// is smooth (sigma_fill >= 6 px), so it is worked on cells of f x f pixels accumulated from the
// members alone, and sampled bilinearly where a nearer pixel needs it. Membership, fill, blur and
// compositing then run only on the tiles where the layer has members or a nearer pixel that the
// fill reaches, and on their neighbours (the blur's reach, <= 9 px, is within a tile), in runs of
// tiles along each tile row with a margin of the blur's radius. Elsewhere the layer is zero.
void fine_layer(const LayerInput& in, CoverageByDepth& depth, int k, double sigma, double sigma_fill, bool blur,
                const cv::Rect& roi, const std::vector<Span>& member_spans, Workspace& ws, cv::Mat& out) {
  const TileBins& tiles = in.tiles;
  const int tx0 = roi.x >> kTileShift, tx1 = (roi.x + roi.width - 1) >> kTileShift;
  const int ty0 = roi.y >> kTileShift, ty1 = (roi.y + roi.height - 1) >> kTileShift;
  const int ntx = tx1 - tx0 + 1, nty = ty1 - ty0 + 1;
  std::vector<std::uint8_t> source(static_cast<std::size_t>(ntx) * nty, 0), nearer(source.size(), 0);
  bool any_nearer = false;
  for (int ty = 0; ty < nty; ++ty)
    for (int tx = 0; tx < ntx; ++tx) {
      const std::size_t t = static_cast<std::size_t>(ty0 + ty) * tiles.cols + (tx0 + tx);
      source[ty * ntx + tx] = tiles.may_hold_members(t, k);
      nearer[ty * ntx + tx] = tiles.may_hold_nearer(t, k);
      any_nearer |= nearer[ty * ntx + tx] != 0;
    }

  // The fill: members averaged into cells, smoothed with sigma_fill.
  thread_local cv::Mat M, ML, D, DL;
  const int ff = reduction(sigma_fill), fs = log2_of(ff);
  const int gx0 = roi.x / ff, gy0 = roi.y / ff;
  const int cw = (roi.x + roi.width + ff - 1) / ff - gx0, ch = (roi.y + roi.height + ff - 1) / ff - gy0;
  std::optional<CellSampling> cols_at, rows_at;
  if (!any_nearer) depth.add_members(in, k, member_spans);
  if (any_nearer) {
    M.create(ch, cw, CV_32FC1), ML.create(ch, cw, CV_32FC1);
    M.setTo(0), ML.setTo(0);
    depth.add_members(in, k, member_spans, fs, gx0, gy0, &M, &ML);
    for (int cy = 0; cy < ch; ++cy) {
      const int h = std::min((gy0 + cy + 1) * ff, roi.y + roi.height) - std::max((gy0 + cy) * ff, roi.y);
      float *pm = M.ptr<float>(cy), *pl = ML.ptr<float>(cy);
      for (int c = 0; c < cw; ++c) {
        const int wdt = std::min((gx0 + c + 1) * ff, roi.x + roi.width) - std::max((gx0 + c) * ff, roi.x);
        const float inv = 1.0f / static_cast<float>(h * wdt);
        pm[c] *= inv, pl[c] *= inv;
      }
    }
    const double fc = static_cast<double>(ff);
    const double s = std::sqrt(std::max(sigma_fill * sigma_fill / (fc * fc) - 0.25, 0.01));
    const int ksize = 2 * static_cast<int>(std::ceil(3.0 * s)) + 1;
    cv::GaussianBlur(M, D, cv::Size(ksize, ksize), s, s, cv::BORDER_REPLICATE);
    cv::GaussianBlur(ML, DL, cv::Size(ksize, ksize), s, s, cv::BORDER_REPLICATE);
    cols_at.emplace(roi.x, roi.width, ff, gx0, cw);
    rows_at.emplace(roi.y, roi.height, ff, gy0, ch);
    // A tile with nearer pixels is a source where the fill reaches it (the cells its pixels
    // sample are not all zero).
    for (int ty = 0; ty < nty; ++ty) {
      const int ya = std::max((ty0 + ty) * kTile, roi.y) - roi.y;
      const int yb = std::min((ty0 + ty + 1) * kTile, roi.y + roi.height) - 1 - roi.y;
      const int ca = rows_at->index[ya], cb = std::min(rows_at->index[yb] + 1, ch - 1);
      for (int tx = 0; tx < ntx; ++tx) {
        std::uint8_t& src = source[ty * ntx + tx];
        if (src || !nearer[ty * ntx + tx]) continue;
        const int xa = std::max((tx0 + tx) * kTile, roi.x) - roi.x;
        const int xb = std::min((tx0 + tx + 1) * kTile, roi.x + roi.width) - 1 - roi.x;
        const int ra = cols_at->index[xa], rb = std::min(cols_at->index[xb] + 1, cw - 1);
        for (int cy = ca; cy <= cb && !src; ++cy) {
          const float* pd = D.ptr<float>(cy);
          for (int c = ra; c <= rb; ++c)
            if (pd[c] != 0.0f) {
              src = 1;
              break;
            }
        }
      }
    }
  }

  // Tiles the layer shows on: its sources and, blurred, their neighbours.
  std::vector<std::uint8_t> shown = source;
  if (blur) {
    for (int ty = 0; ty < nty; ++ty)
      for (int tx = 0; tx < ntx; ++tx) {
        if (!source[ty * ntx + tx]) continue;
        for (int dy = std::max(ty - 1, 0); dy <= std::min(ty + 1, nty - 1); ++dy)
          for (int dx = std::max(tx - 1, 0); dx <= std::min(tx + 1, ntx - 1); ++dx) shown[dy * ntx + dx] = 1;
      }
  }
  const int radius = blur ? static_cast<int>(std::ceil(3.0 * sigma)) : 0;
  const int ksize = 2 * radius + 1;
  for (int ty = 0; ty < nty; ++ty) {
    for (int tx = 0; tx < ntx;) {
      if (!shown[ty * ntx + tx]) {
        ++tx;
        continue;
      }
      int te = tx;
      while (te + 1 < ntx && shown[ty * ntx + te + 1]) ++te;
      const cv::Rect core = cv::Rect((tx0 + tx) * kTile, (ty0 + ty) * kTile, (te - tx + 1) * kTile, kTile) & roi;
      tx = te + 1;
      const cv::Rect work = cv::Rect(core.x - radius, core.y - radius, core.width + 2 * radius,
                                     core.height + 2 * radius) & roi;
      for (int y = work.y; y < work.y + work.height; ++y) {
        const std::int16_t* b = in.bin.ptr<std::int16_t>(y);
        const float* w = in.weight.ptr<float>(y);
        const float* cv_ = in.coverage.ptr<float>(y);
        const float* l = in.radiance.ptr<float>(y);
        float* pa = ws.a.ptr<float>(y);
        float* pp = ws.p.ptr<float>(y);
        const float *d0 = nullptr, *d1 = nullptr, *dl0 = nullptr, *dl1 = nullptr;
        float tv = 0.0f;
        if (any_nearer) {
          const int j = rows_at->index[y - roi.y];
          const int j1 = std::min(j + 1, ch - 1);
          tv = rows_at->frac[y - roi.y];
          d0 = D.ptr<float>(j), d1 = D.ptr<float>(j1), dl0 = DL.ptr<float>(j), dl1 = DL.ptr<float>(j1);
        }
        for (int x = work.x; x < work.x + work.width; ++x) {
          float mk = 0.0f, nk = 0.0f;
          if (b[x] >= 0) {
            if (b[x] == k) {
              mk = w[x], nk = 1.0f - w[x];
            } else if (b[x] + 1 == k) {
              mk = 1.0f - w[x];
            } else if (b[x] > k) {
              nk = 1.0f;
            }
            mk *= cv_[x], nk *= cv_[x];
          }
          float a = mk, p = mk * l[x];
          if (nk > 0.0f && any_nearer) {
            const int i = cols_at->index[x - roi.x], i1 = std::min(i + 1, cw - 1);
            const float t = cols_at->frac[x - roi.x];
            const float da = d0[i] + t * (d0[i1] - d0[i]), db = d1[i] + t * (d1[i1] - d1[i]);
            const float la = dl0[i] + t * (dl0[i1] - dl0[i]), lb = dl1[i] + t * (dl1[i1] - dl1[i]);
            const float d = da + tv * (db - da), dl = la + tv * (lb - la);
            const float ext = nk * std::min(50.0f * d, 1.0f);
            a += ext;
            p += ext * (d > 1e-6f ? dl / d : 0.0f);
          }
          pa[x] = a, pp[x] = p;
        }
      }
      cv::Mat a = ws.a(work), p = ws.p(work);
      if (blur) {
        cv::Mat ba = ws.ba(work), bp = ws.bp(work);
        cv::GaussianBlur(a, ba, cv::Size(ksize, ksize), sigma, sigma, cv::BORDER_REPLICATE | cv::BORDER_ISOLATED);
        cv::GaussianBlur(p, bp, cv::Size(ksize, ksize), sigma, sigma, cv::BORDER_REPLICATE | cv::BORDER_ISOLATED);
        a = ws.ba(work), p = ws.bp(work);
      }
      for (int y = core.y; y < core.y + core.height; ++y) {
        const float* pa = a.ptr<float>(y - work.y) + (core.x - work.x);
        const float* pp = p.ptr<float>(y - work.y) + (core.x - work.x);
        float* o = out.ptr<float>(y) + core.x;
        for (int x = 0; x < core.width; ++x) o[x] = pp[x] + (1.0f - std::min(pa[x], 1.0f)) * o[x];
      }
    }
  }
}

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
                     float background, const DefocusBlurOptions& options, const cv::Mat& coverage) {
  cv::Mat out;
  defocus_blur(radiance, signed_coc_px, part_mask, background, options, coverage, out);
  return out;
}

void defocus_blur(const cv::Mat& radiance, const cv::Mat& signed_coc_px, const cv::Mat& part_mask, float background,
                  const DefocusBlurOptions& options, const cv::Mat& coverage_in, cv::Mat& out) {
  options.check();
  LOUPE_CHECK(radiance.type() == CV_32FC1 && signed_coc_px.type() == CV_32FC1 &&
                  part_mask.type() == CV_8UC1 && radiance.size() == signed_coc_px.size() &&
                  radiance.size() == part_mask.size(),
              "defocus_blur: radiance/CoC CV_32FC1 and mask CV_8UC1 of one size");
  LOUPE_CHECK(coverage_in.empty() || (coverage_in.type() == CV_32FC1 && coverage_in.size() == radiance.size()),
              "defocus_blur: coverage must be CV_32FC1 of the radiance's size");
  thread_local Workspace ws;
  ws.ensure(radiance.size());
  // Each part pixel counts by the fraction of it the parts cover (1 without a coverage image).
  const cv::Mat& coverage = coverage_in.empty() ? ws.ones_of(radiance.size()) : coverage_in;
  const int rows = radiance.rows, cols = radiance.cols;

  float coc_min = std::numeric_limits<float>::max(), coc_max = -coc_min;
  for (int r = 0; r < rows; ++r) {
    const float* c = signed_coc_px.ptr<float>(r);
    const std::uint8_t* m = part_mask.ptr<std::uint8_t>(r);
    for (int x = 0; x < cols; ++x)
      if (m[x]) coc_min = std::min(coc_min, c[x]), coc_max = std::max(coc_max, c[x]);
  }
  LOUPE_CHECK(out.data == nullptr || (out.data != radiance.data && out.data != signed_coc_px.data),
              "defocus_blur: out must not be an input");
  out.create(radiance.size(), CV_32FC1);
  out.setTo(background);
  if (coc_min > coc_max) return;  // no part: the uniform background
  const std::vector<float> levels = make_levels(coc_min, coc_max, options);
  const int n_levels = static_cast<int>(levels.size());

  // Per pixel: the level just above its CoC (bin) and its tent weight towards that level.
  cv::Mat& bin = ws.bin;
  cv::Mat& weight = ws.weight;
  bin.setTo(-1);
  thread_local TileBins tiles;
  tiles.reset(radiance.size());
  std::vector<int> x0(n_levels, cols), x1(n_levels, -1), y0(n_levels, rows), y1(n_levels, -1);
  // Per level and row: the columns of its members.
  std::vector<std::vector<Span>> member_spans(n_levels, std::vector<Span>(rows));
  std::vector<Span> row_members(n_levels);
  for (int r = 0; r < rows; ++r) {
    const float* c = signed_coc_px.ptr<float>(r);
    const std::uint8_t* m = part_mask.ptr<std::uint8_t>(r);
    std::int16_t* b = bin.ptr<std::int16_t>(r);
    float* w = weight.ptr<float>(r);
    std::fill(row_members.begin(), row_members.end(), Span{});
    for (int x = 0; x < cols; ++x) {
      if (!m[x]) continue;
      // The last level at or above the CoC (levels descend; levels[0] >= every CoC).
      const float cx = c[x];
      const int k = std::max(static_cast<int>(std::partition_point(levels.begin(), levels.end(),
                                                                   [cx](float l) { return l >= cx; }) -
                                              levels.begin()) - 1,
                             0);
      if (k + 1 == n_levels) {  // at (or beyond) the nearest level
        b[x] = static_cast<std::int16_t>(k - 1 >= 0 ? k - 1 : 0);
        w[x] = k - 1 >= 0 ? 0.0f : 1.0f;
        if (k - 1 >= 0) row_members[k - 1].add(x);
        row_members[k].add(x);
      } else {
        const float t = (cx - levels[k + 1]) / (levels[k] - levels[k + 1]);
        b[x] = static_cast<std::int16_t>(k);
        w[x] = std::clamp(t, 0.0f, 1.0f);
        row_members[k].add(x);
        row_members[k + 1].add(x);
      }
      tiles.add(x, r, b[x]);
    }
    for (int k = 0; k < n_levels; ++k) {
      const Span& s = row_members[k];
      if (s.x1 < s.x0) continue;
      member_spans[k][r] = s;
      x0[k] = std::min(x0[k], s.x0), x1[k] = std::max(x1[k], s.x1);
      y0[k] = std::min(y0[k], r), y1[k] = std::max(y1[k], r);
    }
  }
  // The widest blur in front of each level: how far behind nearer parts a layer must be
  // continued to be seen through their blurred silhouettes.
  std::vector<double> nearer_sigma(n_levels, 0.0);
  for (int k = n_levels - 2; k >= 0; --k)
    nearer_sigma[k] = std::max(nearer_sigma[k + 1], x1[k + 1] < 0 ? 0.0 : defocus_sigma_px(levels[k + 1], options.in_focus_sigma_px));

  const LayerInput input{radiance, bin, weight, coverage, tiles};
  thread_local CoverageByDepth by_depth;
  const cv::Size half((cols + 1) / 2, (rows + 1) / 2);
  by_depth.all.create(half, CV_32FC1), by_depth.behind.create(half, CV_32FC1);
  by_depth.all.setTo(0), by_depth.behind.setTo(0);
  for (int r = 0; r < rows; ++r) {
    const std::int16_t* b = bin.ptr<std::int16_t>(r);
    const float* c = coverage.ptr<float>(r);
    float* all = by_depth.all.ptr<float>(r >> 1);
    for (int x = 0; x < cols; ++x)
      if (b[x] >= 0) all[x >> 1] += c[x];
  }
  for (int k = 0; k < n_levels; ++k) {  // back to front
    if (x1[k] < 0) continue;
    const double sigma = defocus_sigma_px(levels[k], options.in_focus_sigma_px);
    const double sigma_fill = std::max({2.0 * sigma, 6.0, nearer_sigma[k]});  // >= 6: runs reduced
    const int margin = static_cast<int>(std::ceil(3.0 * sigma + 3.0 * sigma_fill)) + 1;
    const cv::Rect roi = cv::Rect(cv::Point(x0[k] - margin, y0[k] - margin),
                                  cv::Point(x1[k] + margin + 1, y1[k] + margin + 1)) &
                         cv::Rect(0, 0, cols, rows);
    const bool blur = sigma >= options.min_sigma_px;
    if (blur && reduction(sigma) > 1) {
      coarse_layer(input, by_depth, k, sigma, sigma_fill, reduction(sigma), roi, member_spans[k], out);
    } else {
      fine_layer(input, by_depth, k, sigma, sigma_fill, blur, roi, member_spans[k], ws, out);
    }
  }
}

}  // namespace loupe::hw
