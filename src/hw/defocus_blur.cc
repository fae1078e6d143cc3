#include "hw/defocus_blur.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace loupe::hw {
namespace {

// A work image whose memory only grows. cv::Mat::create frees and allocates anew whenever the
// size changes, and every layer has a size of its own; glibc gives a freed block of megabytes
// back to the system, so each fresh one cost a page fault per 4 kB when first written: a third
// of paper 000's C1 blur went to the kernel so.
class GrowingImage {
 public:
  // An image of that size and type over this one's memory (what it held before is not kept).
  cv::Mat& reset(cv::Size size, int type) {
    const std::size_t floats = (static_cast<std::size_t>(size.area()) * CV_ELEM_SIZE(type) + 3) / 4;
    if (store_.size() < floats) store_.resize(floats);
    mat_ = cv::Mat(size, type, store_.data());
    return mat_;
  }
  // The image the last reset made, with what it holds now.
  cv::Mat& mat() { return mat_; }

 private:
  std::vector<float> store_;
  cv::Mat mat_;
};

// The power of two by which an image is reduced before a Gaussian of sigma (px) runs on it.
int reduction(double sigma) {
  int f = 1;
  while (sigma / (2 * f) >= 1.5) f *= 2;
  return f;
}

// A narrow Gaussian of sigma (px, reduction(sigma) == 1: wider ones run on cells, CellFill) from
// src into dst (same size; may be a view).
void smooth(const cv::Mat& src, cv::Mat& dst, double sigma) {
  if (sigma < 0.25) {
    src.copyTo(dst);
    return;
  }
  const int k = 2 * static_cast<int>(std::ceil(3.0 * sigma)) + 1;
  // Isolated: src may be a view, and what lies around it in its parent is not part of it.
  cv::GaussianBlur(src, dst, cv::Size(k, k), sigma, sigma, cv::BORDER_REPLICATE | cv::BORDER_ISOLATED);
}

// The continuation's fill: a layer's membership m and radiance ml smoothed with a Gaussian wide
// enough to run reduced (reduction(sigma) > 1; near-focus layers have sigma >= 6 px): reduced by
// area to ceil(size / f) cells, blurred there with the rest of the Gaussian (reduction by f and
// linear expansion add about (f/2)^2 of variance, which the coarse kernel leaves out), linear
// back. The cells are summed row by row as the shares are made and read back row by row only as
// the continuation uses it: the full-size images of merging, reducing and expanding the pair with
// cv::resize cost 18 ms of each of C1's near-focus layers. The cells and the weights are those of
// cv::resize's INTER_AREA and INTER_LINEAR, so the fill is the one cv::resize gave to within
// rounding: the line extraction of paper 000's features is sensitive enough to a fill of other
// cells (cells of exactly f pixels moved one of B's lines in C1 by 1.6 px).
class CellFill {
 public:
  // An area of `size` pixels (or cells of a coarse layer) and the fill's sigma in those units.
  void start(cv::Size size, double sigma) {
    size_ = size;
    f_ = reduction(sigma);
    sigma_ = sigma;
    cells_ = cv::Size((size.width + f_ - 1) / f_, (size.height + f_ - 1) / f_);
    area_weights(size.width, cells_.width, cols_);
    area_weights(size.height, cells_.height, rows_);
    sum_m_.reset(cells_, CV_32FC1).setTo(0);
    sum_ml_.reset(cells_, CV_32FC1).setTo(0);
    row_m_.resize(static_cast<std::size_t>(cells_.width)), row_ml_.resize(row_m_.size());
  }
  // Row r of the area's m and ml into the sums of its cells.
  void add_row(int r, const float* m, const float* ml) {
    for (int c = 0; c < cells_.width; ++c) row_m_[c] = row_ml_[c] = 0.0f;
    for (const Weight& w : cols_.weights) {
      float a = 0.0f, b = 0.0f;
      int x = w.x0;
#if CV_SIMD
      cv::v_float32 va = cv::vx_setzero_f32(), vb = cv::vx_setzero_f32();
      for (; x + cv::v_float32::nlanes <= w.x1; x += cv::v_float32::nlanes)
        va += cv::vx_load(m + x), vb += cv::vx_load(ml + x);
      a = cv::v_reduce_sum(va), b = cv::v_reduce_sum(vb);
#endif
      for (; x < w.x1; ++x) a += m[x], b += ml[x];
      row_m_[w.cell] += w.w * a, row_ml_[w.cell] += w.w * b;
    }
    for (int i = rows_.first[r]; i < rows_.first[r + 1]; ++i) {
      const Weight& w = rows_.by_pixel[i];
      float *sm = sum_m_.mat().ptr<float>(w.cell), *sl = sum_ml_.mat().ptr<float>(w.cell);
      for (int c = 0; c < cells_.width; ++c) sm[c] += w.w * row_m_[c], sl[c] += w.w * row_ml_[c];
    }
  }
  // The rest of the Gaussian on the cells and the columns' places between cell centres.
  void finish() {
    const double s = std::sqrt(std::max(sigma_ * sigma_ / (f_ * f_) - 0.25, 0.01));
    const int k = 2 * static_cast<int>(std::ceil(3.0 * s)) + 1;
    cv::GaussianBlur(sum_m_.mat(), d_.reset(cells_, CV_32FC1), cv::Size(k, k), s, s, cv::BORDER_REPLICATE);
    cv::GaussianBlur(sum_ml_.mat(), dl_.reset(cells_, CV_32FC1), cv::Size(k, k), s, s, cv::BORDER_REPLICATE);
    xi_.resize(static_cast<std::size_t>(size_.width)), xt_.resize(xi_.size());
    run_start_.clear();
    for (int x = 0; x < size_.width; ++x) {
      place(x, size_.width, cells_.width, xi_[x], xt_[x]);
      if (x == 0 || xi_[x] != xi_[x - 1]) run_start_.push_back(x);
    }
    run_start_.push_back(size_.width);
    rd_.resize(static_cast<std::size_t>(cells_.width)), rdl_.resize(rd_.size());
  }
  // The fill along row r: d (membership) and dl (radiance), size.width values each.
  void row(int r, float* d, float* dl) {
    int j;
    float t;
    place(r, size_.height, cells_.height, j, t);
    const int j1 = std::min(j + 1, cells_.height - 1);
    const cv::Mat& D = d_.mat();
    const cv::Mat& DL = dl_.mat();
    const float *d0 = D.ptr<float>(j), *d1 = D.ptr<float>(j1), *l0 = DL.ptr<float>(j), *l1 = DL.ptr<float>(j1);
    for (int c = 0; c < cells_.width; ++c) rd_[c] = d0[c] + t * (d1[c] - d0[c]), rdl_[c] = l0[c] + t * (l1[c] - l0[c]);
    rd_.push_back(rd_.back()), rdl_.push_back(rdl_.back());  // the last cell has no right neighbour
    // Runs of pixels between the same two cell centres, several at a time.
    for (std::size_t q = 0; q + 1 < run_start_.size(); ++q) {
      const int i = xi_[run_start_[q]];
      const float d0 = rd_[i], dd = rd_[i + 1] - rd_[i], l0 = rdl_[i], dd_l = rdl_[i + 1] - rdl_[i];
      int x = run_start_[q];
      const int xe = run_start_[q + 1];
#if CV_SIMD
      const cv::v_float32 vd0 = cv::vx_setall_f32(d0), vdd = cv::vx_setall_f32(dd);
      const cv::v_float32 vl0 = cv::vx_setall_f32(l0), vdl = cv::vx_setall_f32(dd_l);
      for (; x + cv::v_float32::nlanes <= xe; x += cv::v_float32::nlanes) {
        const cv::v_float32 u = cv::vx_load(xt_.data() + x);
        cv::v_store(d + x, vd0 + u * vdd), cv::v_store(dl + x, vl0 + u * vdl);
      }
#endif
      for (; x < xe; ++x) d[x] = d0 + xt_[x] * dd, dl[x] = l0 + xt_[x] * dd_l;
    }
    rd_.pop_back(), rdl_.pop_back();
  }

 private:
  // A run [x0, x1) of pixels that goes into `cell` with weight w (INTER_AREA's: the overlap of
  // the pixel and the cell's interval, over that interval's length).
  struct Weight {
    int cell, x0, x1;
    float w;
  };
  struct AreaWeights {
    std::vector<Weight> weights;   // by cell
    std::vector<Weight> by_pixel;  // the same one pixel each, by pixel: pixel x's are
    std::vector<int> first;        // by_pixel[first[x], first[x + 1])
  };
  // cv::resize's INTER_AREA from n pixels to cells of n / cells pixels each (its table of weights).
  static void area_weights(int n, int cells, AreaWeights& out) {
    out.weights.clear();
    const double scale = static_cast<double>(n) / cells;
    for (int c = 0; c < cells; ++c) {
      const double fx1 = c * scale, fx2 = fx1 + scale;
      const double width = std::min(scale, n - fx1);
      int x1 = static_cast<int>(std::ceil(fx1)), x2 = static_cast<int>(std::floor(fx2));
      x2 = std::min(x2, n - 1), x1 = std::min(x1, x2);
      if (x1 - fx1 > 1e-3) out.weights.push_back({c, x1 - 1, x1, static_cast<float>((x1 - fx1) / width)});
      if (x2 > x1) out.weights.push_back({c, x1, x2, static_cast<float>(1.0 / width)});
      if (fx2 - x2 > 1e-3)
        out.weights.push_back({c, x2, x2 + 1, static_cast<float>(std::min(std::min(fx2 - x2, 1.0), width) / width)});
    }
    out.by_pixel.clear();
    for (const Weight& w : out.weights)
      for (int x = w.x0; x < w.x1; ++x) out.by_pixel.push_back({w.cell, x, x + 1, w.w});
    std::stable_sort(out.by_pixel.begin(), out.by_pixel.end(), [](const Weight& a, const Weight& b) { return a.x0 < b.x0; });
    out.first.assign(static_cast<std::size_t>(n) + 1, static_cast<int>(out.by_pixel.size()));
    for (std::size_t i = out.by_pixel.size(); i-- > 0;) out.first[out.by_pixel[i].x0] = static_cast<int>(i);
    for (int x = n; x-- > 0;) out.first[x] = std::min(out.first[x], out.first[x + 1]);
  }
  // Pixel x's place between the centres of the cells, as INTER_LINEAR maps an image of `cells`
  // pixels onto n: cell i and the fraction t towards i + 1.
  static void place(int x, int n, int cells, int& i, float& t) {
    const float u = std::clamp((static_cast<float>(x) + 0.5f) * static_cast<float>(cells) / static_cast<float>(n) - 0.5f,
                               0.0f, static_cast<float>(cells - 1));
    i = std::min(static_cast<int>(u), std::max(cells - 2, 0));
    t = cells > 1 ? u - static_cast<float>(i) : 0.0f;
  }
  cv::Size size_, cells_;
  int f_ = 1;
  double sigma_ = 0.0;
  AreaWeights cols_, rows_;
  GrowingImage sum_m_, sum_ml_, d_, dl_;
  std::vector<float> row_m_, row_ml_;
  std::vector<int> xi_, run_start_;
  std::vector<float> xt_, rd_, rdl_;
};

// Full-frame work images, kept between calls: fresh 20 MB buffers per layer cost more in page
// faults than the blur itself.
struct Workspace {
  cv::Mat m, n, ns, ml, a, p, c, q, d, ba, bp, bc, bq, weight, bin, ones, cont, cont_radiance, cont_sigma, uncovered;
  void ensure(cv::Size size) {
    for (cv::Mat* x : {&m, &n, &ns, &ml, &a, &p, &c, &q, &d, &ba, &bp, &bc, &bq, &weight, &cont, &cont_radiance, &cont_sigma,
                       &uncovered})
      x->create(size, CV_32FC1);
    bin.create(size, CV_16SC1);
  }
  const cv::Mat& ones_of(cv::Size size) {
    if (ones.size() != size) ones = cv::Mat(size, CV_32FC1, cv::Scalar(1.0f));
    return ones;
  }
};

// The frame being composited, back to front: its radiance, and how much of each pixel is the
// continuation of a farther layer of the same surface behind nearer pixels (coverage and
// premultiplied radiance). The continuation hides the seams between levels; where a nearer layer
// of that surface comes, it takes the continuation's place before it hides anything (a surface
// does not hide itself: a thin lens spreads each of its points alone), and what no layer took is
// dropped off the parts at the end. Without that, a silhouette came out about half a sigma
// outwards: the continuation and the nearer layer, each blurred across it, covered 1 - (1 - a)^2.
struct Composite {
  cv::Mat out, cont, cont_radiance;
  cv::Mat cont_sigma;  // the continuation's blur sigma times its coverage
  cv::Mat uncovered;   // the fraction of each pixel where the background shows
  float sigma = 0.0f;  // the blur of the layer being laid
  float background = 0.0f;
  bool continued = false;  // some layer laid same-surface continuation (cont, cont_radiance in use)
};

// One row of the composite's continuation, from one column on.
struct ContinuedRow {
  float *C, *Q, *S, *U;  // continuation coverage, radiance, sigma times coverage; uncovered
  ContinuedRow(Composite& comp, int y, int x0)
      : C(comp.cont.ptr<float>(y) + x0),
        Q(comp.cont_radiance.ptr<float>(y) + x0),
        S(comp.cont_sigma.ptr<float>(y) + x0),
        U(comp.uncovered.ptr<float>(y) + x0) {}
};

// A layer of coverage a and premultiplied radiance p, and c and q more of its own same-surface
// continuation, over pixel x of the composite (o, row).
inline void lay_pixel(float a, float p, float c, float q, const Composite& comp, float& o, const ContinuedRow& row,
                      int x) {
  float &C = row.C[x], &Q = row.Q[x], &S = row.S[x], &U = row.U[x];
  a = std::min(a + c, 1.0f), p += q;
  // The part of the layer that takes the continuation's place; where its surface is there, the
  // rest first covers what the background showed through (one surface does not hide itself),
  // and only what is left of it hides the rest of the pixel.
  const float c0 = C;
  const float r = std::min(a, c0);
  const float f = std::min(1.0f, 20.0f * c0) * std::min(a - r, U);
  const float keep = std::min(1.0f, (1.0f - a) / std::max(1.0f - c0 - f, 1e-6f));
  const float k = r / std::max(c0, 1e-30f);
  o -= k * Q + f * comp.background, Q -= k * Q, S -= k * S, C -= r, U -= f;
  o = p + keep * o, C = c + keep * C, Q = q + keep * Q, S = comp.sigma * c + keep * S, U = keep * U;
}

// Row pointers into a layer's blurred images (c, q null: the layer has no continuation) and the
// composite's, n pixels from the same column.
struct LayerRow {
  const float *a, *p, *c, *q;
};
void lay_row(const LayerRow& l, int n, float* o, Composite& comp, int y, int x0) {
  if (!comp.continued) {
    for (int x = 0; x < n; ++x) o[x] = l.p[x] + (1.0f - std::min(l.a[x], 1.0f)) * o[x];
    return;
  }
  const ContinuedRow row(comp, y, x0);
  for (int x = 0; x < n; ++x) lay_pixel(l.a[x], l.p[x], l.c ? l.c[x] : 0.0f, l.q ? l.q[x] : 0.0f, comp, o[x], row, x);
}

// A layer near focus (blurred at full resolution) often covers a few per cent of its work area:
// its blur and compositing run only on the tiles of kTile x kTile pixels where it is non-zero and
// on their neighbours (the blur reaches <= 9 px there), in runs along each row of tiles, each with
// a margin of the blur's radius. Everywhere else the layer is exactly zero and leaves the
// composite as it was, and within the margin OpenCV's separable Gaussian computes each output from
// the same inputs as over the whole area, so the frame is the same bit for bit (the formation
// reference test compares against frames made before).
constexpr int kTileShift = 5, kTile = 1 << kTileShift;

// A layer's images over roi: coverage a, premultiplied radiance p and, where it is continued
// behind nearer pixels of its own surface, that continuation's coverage c and radiance q (empty:
// none); b* are the work images their blurs go to.
struct LayerImages {
  cv::Mat a, p, c, q;
  cv::Mat ba, bp, bc, bq;
};

// The layer blurred with sigma and laid over the composite, on the tiles of `source` (ntx x nty
// tiles from the one holding roi's corner) and their neighbours.
void blur_and_composite_on_tiles(LayerImages& l, double sigma, const cv::Rect& roi,
                                 const std::vector<std::uint8_t>& source, int ntx, int nty, Composite& comp) {
  const int tx0 = roi.x >> kTileShift, ty0 = roi.y >> kTileShift;
  std::vector<std::uint8_t> shown(source.size(), 0);
  for (int ty = 0; ty < nty; ++ty)
    for (int tx = 0; tx < ntx; ++tx) {
      if (!source[ty * ntx + tx]) continue;
      for (int dy = std::max(ty - 1, 0); dy <= std::min(ty + 1, nty - 1); ++dy)
        for (int dx = std::max(tx - 1, 0); dx <= std::min(tx + 1, ntx - 1); ++dx) shown[dy * ntx + dx] = 1;
    }
  const int radius = static_cast<int>(std::ceil(3.0 * sigma));
  const int k = 2 * radius + 1;
  const bool has_c = !l.c.empty();
  for (int ty = 0; ty < nty; ++ty) {
    for (int tx = 0; tx < ntx;) {
      if (!shown[ty * ntx + tx]) {
        ++tx;
        continue;
      }
      int te = tx;
      while (te + 1 < ntx && shown[ty * ntx + te + 1]) ++te;
      // In roi's coordinates (the layer's images are views of it).
      const cv::Rect area(0, 0, roi.width, roi.height);
      const cv::Rect core =
          cv::Rect((tx0 + tx) * kTile - roi.x, (ty0 + ty) * kTile - roi.y, (te - tx + 1) * kTile, kTile) & area;
      tx = te + 1;
      const cv::Rect work =
          cv::Rect(core.x - radius, core.y - radius, core.width + 2 * radius, core.height + 2 * radius) & area;
      // Isolated: within roi the blur sees what the blur of the whole roi saw around the core.
      const auto blur = [&](const cv::Mat& src, cv::Mat& dst) {
        cv::Mat dw = dst(work);
        cv::GaussianBlur(src(work), dw, cv::Size(k, k), sigma, sigma, cv::BORDER_REPLICATE | cv::BORDER_ISOLATED);
      };
      blur(l.a, l.ba);
      blur(l.p, l.bp);
      if (has_c) blur(l.c, l.bc), blur(l.q, l.bq);
      for (int y = core.y; y < core.y + core.height; ++y) {
        const LayerRow row{l.ba.ptr<float>(y) + core.x, l.bp.ptr<float>(y) + core.x,
                           has_c ? l.bc.ptr<float>(y) + core.x : nullptr, has_c ? l.bq.ptr<float>(y) + core.x : nullptr};
        const int fy = y + roi.y, fx = roi.x + core.x;
        lay_row(row, core.width, comp.out.ptr<float>(fy) + fx, comp, fy, fx);
      }
    }
  }
}

// Per row of the frame, the columns [x0, x1] a layer's work needs (x1 < x0: none).
struct Span {
  int x0 = std::numeric_limits<int>::max(), x1 = -1;
  void add(int x) { x0 = std::min(x0, x), x1 = std::max(x1, x); }
  void add(const Span& s) { x0 = std::min(x0, s.x0), x1 = std::max(x1, s.x1); }
};

// Lays n pixels of a coarse layer over out: pixel x's coverage and premultiplied radiance are the
// cell values a0 + t[x] da and p0 + t[x] dp (the pixels between two cell centres). Four or eight
// at a time, with the same arithmetic as one at a time.
void lay_run(float* out, const float* t, int n, float a0, float da, float p0, float dp) {
  int x = 0;
#if CV_SIMD
  const cv::v_float32 va0 = cv::vx_setall_f32(a0), vda = cv::vx_setall_f32(da);
  const cv::v_float32 vp0 = cv::vx_setall_f32(p0), vdp = cv::vx_setall_f32(dp), one = cv::vx_setall_f32(1.0f);
  for (; x + cv::v_float32::nlanes <= n; x += cv::v_float32::nlanes) {
    const cv::v_float32 vt = cv::vx_load(t + x);
    const cv::v_float32 a = va0 + vt * vda, p = vp0 + vt * vdp;
    cv::v_store(out + x, p + (one - cv::v_min(a, one)) * cv::vx_load(out + x));
  }
#endif
  for (; x < n; ++x) {
    const float a = a0 + t[x] * da, p = p0 + t[x] * dp;
    out[x] = p + (1.0f - std::min(a, 1.0f)) * out[x];
  }
}

// The same with the continuation: cell values v0[i] + t[x] dv[i] for a, p, c, q (i = 0..3).
void lay_run_continued(float* out, const ContinuedRow& row, const Composite& comp, const float* t, int n,
                       const float v0[4], const float dv[4]) {
  for (int x = 0; x < n; ++x) {
    const float u = t[x];
    lay_pixel(v0[0] + u * dv[0], v0[1] + u * dv[1], v0[2] + u * dv[2], v0[3] + u * dv[3], comp, out[x], row, x);
  }
}

// Pixel x's share in layer k: its membership and the coverage that lies nearer, split into the
// same surface (its own share in the next level, and pixels at most `same_levels` levels nearer)
// and what lies beyond a depth jump (a nearer part over this one). same_levels < 0: all of it
// counts as a jump.
struct Share {
  float m = 0.0f, same = 0.0f, jump = 0.0f;
};
inline Share share_in_layer(int b, float w, float coverage, int k, int same_levels) {
  Share s;
  if (b < 0) return s;
  if (b == k) {
    s.m = w * coverage;
    (same_levels >= 0 ? s.same : s.jump) = (1.0f - w) * coverage;
  } else if (b + 1 == k) {
    s.m = (1.0f - w) * coverage;
  } else if (b > k) {
    (b - k <= same_levels ? s.same : s.jump) = coverage;
  }
  return s;
}

// Layer pixel (or cell) continued behind nearer coverage: membership m and premultiplied radiance
// ml, plus the nearer coverage beyond a jump (which joins the layer) and of the same surface (its
// continuation c, q), both filled with the layer's smoothed radiance (dl / d) and faded out where
// the layer is far away (d small).
struct Continued {
  float a, p, c, q;
};
inline Continued continue_behind(float m, float ml, float jump, float same, float d, float dl) {
  const float fade = std::min(50.0f * d, 1.0f);
  const float fill = d > 1e-6f ? dl / d : 0.0f;
  const float ext = jump * fade, c = same * fade;
  return {m + ext, ml + ext * fill, c, c * fill};
}

// share_in_layer over n pixels of a row, and each member's radiance m * l; any_nearer and any_same
// become true where nearer coverage (of either kind) and of the same surface is met. Four or eight
// at a time, with the same arithmetic as one at a time (each value is one of the same products,
// chosen, not summed).
void share_row(const std::int16_t* b, const float* w, const float* coverage, const float* l, int n, int k,
               int same_levels, float* pm, float* pn, float* pns, float* pl, bool& any_nearer, bool& any_same) {
  int x = 0;
#if CV_SIMD
  const cv::v_int32 vk = cv::vx_setall_s32(k), v_before = cv::vx_setall_s32(k - 1), v_none = cv::vx_setall_s32(-1);
  const cv::v_int32 v_last_same = cv::vx_setall_s32(k + same_levels);  // b - k <= same_levels
  const cv::v_float32 one = cv::vx_setall_f32(1.0f), zero = cv::vx_setzero_f32();
  const bool rest_is_same = same_levels >= 0;
  cv::v_float32 max_nearer = zero, max_same = zero;
  for (; x + cv::v_float32::nlanes <= n; x += cv::v_float32::nlanes) {
    const cv::v_int32 vb = cv::vx_load_expand(b + x);
    const cv::v_float32 vw = cv::vx_load(w + x), vc = cv::vx_load(coverage + x);
    const cv::v_float32 wc = vw * vc, rc = (one - vw) * vc;
    const cv::v_float32 at_k = cv::v_reinterpret_as_f32(vb == vk);
    const cv::v_float32 below_k = cv::v_reinterpret_as_f32((vb == v_before) & (vb > v_none));
    const cv::v_int32 beyond = vb > vk;
    const cv::v_float32 beyond_same = cv::v_reinterpret_as_f32(beyond & (vb <= v_last_same));
    const cv::v_float32 beyond_jump = cv::v_reinterpret_as_f32(beyond & (vb > v_last_same));
    const cv::v_float32 m = cv::v_select(at_k, wc, cv::v_select(below_k, rc, zero));
    const cv::v_float32 rest = cv::v_select(at_k, rc, zero);
    const cv::v_float32 same = cv::v_select(beyond_same, vc, rest_is_same ? rest : zero);
    const cv::v_float32 jump = cv::v_select(beyond_jump, vc, rest_is_same ? zero : rest);
    cv::v_store(pm + x, m);
    cv::v_store(pn + x, jump);
    cv::v_store(pns + x, same);
    cv::v_store(pl + x, m * cv::vx_load(l + x));
    max_nearer = cv::v_max(max_nearer, cv::v_max(jump, same));
    max_same = cv::v_max(max_same, same);
  }
  any_nearer |= cv::v_reduce_max(max_nearer) > 0.0f;
  any_same |= cv::v_reduce_max(max_same) > 0.0f;
#endif
  for (; x < n; ++x) {
    const Share sh = share_in_layer(b[x], w[x], coverage[x], k, same_levels);
    pm[x] = sh.m, pn[x] = sh.jump, pns[x] = sh.same, pl[x] = sh.m * l[x];
    any_nearer |= sh.jump > 0.0f || sh.same > 0.0f;
    any_same |= sh.same > 0.0f;
  }
}

// continue_behind over n pixels of a row (c, q null: not wanted), four or eight at a time with
// the same arithmetic as one at a time.
void continue_row(const float* m, const float* ml, const float* jump, const float* same, const float* d,
                  const float* dl, int n, float* a, float* p, float* c, float* q) {
  int x = 0;
#if CV_SIMD
  const cv::v_float32 one = cv::vx_setall_f32(1.0f), zero = cv::vx_setzero_f32();
  const cv::v_float32 fifty = cv::vx_setall_f32(50.0f), tiny = cv::vx_setall_f32(1e-6f);
  for (; x + cv::v_float32::nlanes <= n; x += cv::v_float32::nlanes) {
    const cv::v_float32 vd = cv::vx_load(d + x);
    const cv::v_float32 fade = cv::v_min(fifty * vd, one);
    const cv::v_float32 fill = cv::v_select(vd > tiny, cv::vx_load(dl + x) / vd, zero);
    const cv::v_float32 ext = cv::vx_load(jump + x) * fade, vc = cv::vx_load(same + x) * fade;
    cv::v_store(a + x, cv::vx_load(m + x) + ext);
    cv::v_store(p + x, cv::vx_load(ml + x) + ext * fill);
    if (c) cv::v_store(c + x, vc), cv::v_store(q + x, vc * fill);
  }
#endif
  for (; x < n; ++x) {
    const Continued v = continue_behind(m[x], ml[x], jump[x], same[x], d[x], dl[x]);
    a[x] = v.a, p[x] = v.p;
    if (c) c[x] = v.c, q[x] = v.q;
  }
}

// Per cell of kBinCell x kBinCell pixels of the frame and per bin, the sums a coarse layer's
// cells are made of (share_in_layer): of w x coverage and (1 - w) x coverage, those times the
// radiance, and of the coverage of the bins from each one on. Made in one pass over the frame, it
// gives every layer whose cells are kBinCell or more pixels wide its sums from these few cells
// instead of from a pass over every pixel in front of it (C1's seven widest layers each spent
// about 5 ms so).
constexpr int kBinCellShift = 4, kBinCell = 1 << kBinCellShift;
struct BinCells {
  struct Sums {
    float w, r, wl, rl;  // w x coverage, (1 - w) x coverage, each times the radiance
  };
  int gw = 0, gh = 0, n = 0;  // cells across and down; bins
  std::vector<Sums> sums;     // [(cy gw + cx) n + b]
  std::vector<double> from;   // [(cy gw + cx) (n + 1) + b]: coverage of bins b..n-1 (double: a
                              // difference of two is exactly 0 where no bin between has any)
  void build(const cv::Mat& bin, const cv::Mat& weight, const cv::Mat& coverage, const cv::Mat& radiance, int bins) {
    n = bins, gw = (bin.cols + kBinCell - 1) / kBinCell, gh = (bin.rows + kBinCell - 1) / kBinCell;
    const std::size_t cells = static_cast<std::size_t>(gw) * gh;
    sums.assign(cells * n, Sums{0.0f, 0.0f, 0.0f, 0.0f});
    std::vector<double>& cov = cov_;
    cov.assign(cells * n, 0.0);
    for (int y = 0; y < bin.rows; ++y) {
      const std::int16_t* b = bin.ptr<std::int16_t>(y);
      const float *w = weight.ptr<float>(y), *c = coverage.ptr<float>(y), *l = radiance.ptr<float>(y);
      const std::size_t row = static_cast<std::size_t>(y >> kBinCellShift) * gw;
      // Runs of one bin within one cell are summed first.
      int run_b = -1, run_c = 0;
      Sums s{0.0f, 0.0f, 0.0f, 0.0f};
      float sc = 0.0f;
      const auto flush = [&] {
        if (run_b < 0) return;
        const std::size_t i = (row + run_c) * n + run_b;
        sums[i].w += s.w, sums[i].r += s.r, sums[i].wl += s.wl, sums[i].rl += s.rl, cov[i] += sc;
        s = Sums{0.0f, 0.0f, 0.0f, 0.0f}, sc = 0.0f;
      };
      for (int x = 0; x < bin.cols; ++x) {
        if (b[x] < 0) continue;
        const int cx = x >> kBinCellShift;
        if (b[x] != run_b || cx != run_c) flush(), run_b = b[x], run_c = cx;
        const float m = w[x] * c[x], rest = (1.0f - w[x]) * c[x];
        s.w += m, s.r += rest, s.wl += m * l[x], s.rl += rest * l[x], sc += c[x];
      }
      flush();
    }
    from.assign(cells * (n + 1), 0.0);
    for (std::size_t i = 0; i < cells; ++i)
      for (int k = n - 1; k >= 0; --k) from[i * (n + 1) + k] = from[i * (n + 1) + k + 1] + cov[i * n + k];
  }

 private:
  std::vector<double> cov_;
};

// Layer k when its blur runs reduced by f: its membership m, the nearer coverage (same surface
// and beyond a jump) and m * radiance are averaged straight into cells of f x f pixels (aligned to
// the frame), the continuation behind nearer parts and the blurs run on the cells, and the result
// is interpolated bilinearly while it is composited, only where it is non-zero. The fill's weight
// and ratio vary over a scale >= 6 f, so taking them per cell rather than per pixel changes
// nothing visible.
void coarse_layer(const cv::Mat& radiance, const cv::Mat& bin, const cv::Mat& weight, const cv::Mat& coverage, int k,
                  int same_levels, double sigma, double sigma_fill, int f, const cv::Rect& roi,
                  const std::vector<Span>& spans, const BinCells* bin_cells, Composite& comp) {
  const int rows = comp.out.rows, cols = comp.out.cols;
  const int gx0 = roi.x / f, gy0 = roi.y / f;
  const int cw = (roi.x + roi.width + f - 1) / f - gx0, ch = (roi.y + roi.height + f - 1) / f - gy0;
  const int px0 = gx0 * f, py0 = gy0 * f;
  const int px1 = std::min((gx0 + cw) * f, cols), py1 = std::min((gy0 + ch) * f, rows);
  // Cell images: of the layer's members, nearer coverage beyond a jump and of the same surface,
  // members' radiance; their fill; the layer continued; and the blurs of those.
  thread_local GrowingImage store[14];
  const cv::Size cells_size(cw, ch);
  cv::Mat M = store[0].reset(cells_size, CV_32FC1), N = store[1].reset(cells_size, CV_32FC1),
          NS = store[2].reset(cells_size, CV_32FC1), ML = store[3].reset(cells_size, CV_32FC1);
  cv::Mat D = store[4].reset(cells_size, CV_32FC1), DL = store[5].reset(cells_size, CV_32FC1);
  cv::Mat A = store[6].reset(cells_size, CV_32FC1), P = store[7].reset(cells_size, CV_32FC1),
          C = store[8].reset(cells_size, CV_32FC1), Q = store[9].reset(cells_size, CV_32FC1);
  cv::Mat BA = store[10].reset(cells_size, CV_32FC1), BP = store[11].reset(cells_size, CV_32FC1),
          BC = store[12].reset(cells_size, CV_32FC1), BQ = store[13].reset(cells_size, CV_32FC1);
  for (cv::Mat* x : {&M, &N, &NS, &ML}) x->setTo(0);
  if (bin_cells != nullptr && f >= kBinCell) {
    // From the bins' cells: members of bin k share w, and the rest is nearer; members of bin k - 1
    // share 1 - w; bins beyond k are nearer (up to k + same_levels the same surface).
    const BinCells& bc = *bin_cells;
    const int n = bc.n, per = f >> kBinCellShift;
    const int nearest_same = same_levels >= 0 ? std::min(k + same_levels + 1, n) : k + 1;
    for (int cy = 0; cy < ch; ++cy) {
      float *pm = M.ptr<float>(cy), *pn = N.ptr<float>(cy), *pns = NS.ptr<float>(cy), *pl = ML.ptr<float>(cy);
      const int by0 = (gy0 + cy) * per, by1 = std::min(by0 + per, bc.gh);
      for (int c = 0; c < cw; ++c) {
        const int bx0 = (gx0 + c) * per, bx1 = std::min(bx0 + per, bc.gw);
        double m = 0.0, ml = 0.0, rest = 0.0, same = 0.0, jump = 0.0;
        for (int by = by0; by < by1; ++by)
          for (int bx = bx0; bx < bx1; ++bx) {
            const std::size_t cell = static_cast<std::size_t>(by) * bc.gw + bx;
            const BinCells::Sums& e = bc.sums[cell * n + k];
            m += e.w, ml += e.wl, rest += e.r;
            if (k > 0) m += bc.sums[cell * n + k - 1].r, ml += bc.sums[cell * n + k - 1].rl;
            const double* from = bc.from.data() + cell * (n + 1);
            same += from[k + 1] - from[nearest_same], jump += from[nearest_same];
          }
        (same_levels >= 0 ? same : jump) += rest;
        pm[c] = static_cast<float>(m), pl[c] = static_cast<float>(ml);
        pn[c] = static_cast<float>(jump), pns[c] = static_cast<float>(same);
      }
    }
  } else {
    for (int y = py0; y < py1; ++y) {
      const Span& s = spans[y];
      if (s.x1 < s.x0) continue;
      const std::int16_t* b = bin.ptr<std::int16_t>(y);
      const float* w = weight.ptr<float>(y);
      const float* cv_ = coverage.ptr<float>(y);
      const float* l = radiance.ptr<float>(y);
      const int cy = y / f - gy0;
      float *pm = M.ptr<float>(cy), *pn = N.ptr<float>(cy), *pns = NS.ptr<float>(cy), *pl = ML.ptr<float>(cy);
      const int xa = std::max(s.x0, px0), xb = std::min(s.x1 + 1, px1);
      for (int x = xa; x < xb;) {
        const int c = x / f - gx0, xe = std::min((x / f + 1) * f, xb);
        float sm = 0.0f, sn = 0.0f, sns = 0.0f, sl = 0.0f;
        for (; x < xe; ++x) {
          const Share sh = share_in_layer(b[x], w[x], cv_[x], k, same_levels);
          sm += sh.m, sn += sh.jump, sns += sh.same, sl += sh.m * l[x];
        }
        pm[c] += sm, pn[c] += sn, pns[c] += sns, pl[c] += sl;
      }
    }
  }
  bool any_nearer = false, any_same = false;
  for (int cy = 0; cy < ch; ++cy) {
    const float inv_h = 1.0f / static_cast<float>(std::min((gy0 + cy + 1) * f, rows) - (gy0 + cy) * f);
    float *pm = M.ptr<float>(cy), *pn = N.ptr<float>(cy), *pns = NS.ptr<float>(cy), *pl = ML.ptr<float>(cy);
    for (int c = 0; c < cw; ++c) {
      const float inv = inv_h / static_cast<float>(std::min((gx0 + c + 1) * f, cols) - (gx0 + c) * f);
      pm[c] *= inv, pn[c] *= inv, pns[c] *= inv, pl[c] *= inv;
      any_nearer |= pn[c] > 0.0f || pns[c] > 0.0f;
      any_same |= pns[c] > 0.0f;
    }
  }
  const double fc = static_cast<double>(f);
  cv::Mat a = M, p = ML;
  if (any_nearer) {
    const double s_fill = std::sqrt(std::max(sigma_fill * sigma_fill / (fc * fc) - 0.25, 0.01));
    // A wide fill runs on cells of these cells (CellFill), a narrow one on them.
    const bool on_cells = reduction(s_fill) > 1;
    thread_local CellFill fill;
    if (on_cells) {
      fill.start(cells_size, s_fill);
      for (int cy = 0; cy < ch; ++cy) fill.add_row(cy, M.ptr<float>(cy), ML.ptr<float>(cy));
      fill.finish();
    } else {
      smooth(M, D, s_fill);
      smooth(ML, DL, s_fill);
    }
    for (int cy = 0; cy < ch; ++cy) {
      const float *pm = M.ptr<float>(cy), *pn = N.ptr<float>(cy), *pns = NS.ptr<float>(cy), *pl = ML.ptr<float>(cy);
      if (on_cells) fill.row(cy, D.ptr<float>(cy), DL.ptr<float>(cy));
      const float *pd = D.ptr<float>(cy), *pdl = DL.ptr<float>(cy);
      float *pa = A.ptr<float>(cy), *pp = P.ptr<float>(cy), *pc = C.ptr<float>(cy), *pq = Q.ptr<float>(cy);
      for (int c = 0; c < cw; ++c) {
        const Continued v = continue_behind(pm[c], pl[c], pn[c], pns[c], pd[c], pdl[c]);
        pa[c] = v.a, pp[c] = v.p, pc[c] = v.c, pq[c] = v.q;
      }
    }
    a = A, p = P;
  }
  const double s = std::sqrt(std::max(sigma * sigma / (fc * fc) - 0.25, 0.01));
  const int ksize = 2 * static_cast<int>(std::ceil(3.0 * s)) + 1;
  const auto blur = [&](const cv::Mat& src, cv::Mat& dst) {
    cv::GaussianBlur(src, dst, cv::Size(ksize, ksize), s, s, cv::BORDER_REPLICATE);
  };
  blur(a, BA);
  blur(p, BP);
  if (any_same) {
    blur(C, BC);
    blur(Q, BQ);
  }
  const cv::Mat* cells[4] = {&BA, &BP, &BC, &BQ};
  const int n_images = any_same ? 4 : 2;

  // Composite: pixel x lies at cell coordinate (x + 0.5) / f - 0.5 (clamped at the ends).
  std::vector<int> xi(static_cast<std::size_t>(px1 - px0));
  std::vector<float> xt(xi.size());
  for (int x = px0; x < px1; ++x) {
    const float u = std::clamp((static_cast<float>(x) + 0.5f) / static_cast<float>(f) - 0.5f -
                                   static_cast<float>(gx0), 0.0f, static_cast<float>(cw - 1));
    const int i = std::min(static_cast<int>(u), std::max(cw - 2, 0));
    xi[x - px0] = i, xt[x - px0] = cw > 1 ? u - static_cast<float>(i) : 0.0f;
  }
  // Runs of pixels between the same two cell centres: [run_start[r], run_start[r + 1]) uses cell
  // run_cell[r] and the next.
  std::vector<int> run_start, run_cell;
  for (int x = px0; x < px1; ++x)
    if (x == px0 || xi[x - px0] != xi[x - px0 - 1]) run_start.push_back(x), run_cell.push_back(xi[x - px0]);
  run_start.push_back(px1);
  std::vector<float> rv[4];
  for (auto& r : rv) r.assign(cw + 1, 0.0f);
  for (int y = py0; y < py1; ++y) {
    const float v = std::clamp((static_cast<float>(y) + 0.5f) / static_cast<float>(f) - 0.5f -
                                   static_cast<float>(gy0), 0.0f, static_cast<float>(ch - 1));
    const int j = std::min(static_cast<int>(v), std::max(ch - 2, 0));
    const float t = ch > 1 ? v - static_cast<float>(j) : 0.0f;
    const int j1 = std::min(j + 1, ch - 1);
    int c0 = cw, c1 = -1;
    for (int i = 0; i < n_images; ++i) {
      const float *r0 = cells[i]->ptr<float>(j), *r1 = cells[i]->ptr<float>(j1);
      float* r = rv[i].data();
      for (int c = 0; c < cw; ++c) {
        r[c] = r0[c] + t * (r1[c] - r0[c]);
        if (r[c] != 0.0f) c0 = std::min(c0, c), c1 = std::max(c1, c);
      }
      r[cw] = r[cw - 1];
    }
    if (c1 < 0) continue;
    const int xa = std::max(px0, (gx0 + c0 - 1) * f), xb = std::min(px1, (gx0 + c1 + 2) * f);
    float* o = comp.out.ptr<float>(y);
    for (std::size_t r = 0; r + 1 < run_start.size(); ++r) {
      const int s = std::max(run_start[r], xa), e = std::min(run_start[r + 1], xb);
      if (e <= s) continue;
      const int i = run_cell[r];
      if (!comp.continued) {
        lay_run(o + s, xt.data() + (s - px0), e - s, rv[0][i], rv[0][i + 1] - rv[0][i], rv[1][i],
                rv[1][i + 1] - rv[1][i]);
        continue;
      }
      float v0[4], dv[4];
      for (int q = 0; q < 4; ++q) {
        v0[q] = q < n_images ? rv[q][i] : 0.0f;
        dv[q] = q < n_images ? rv[q][i + 1] - rv[q][i] : 0.0f;
      }
      lay_run_continued(o + s, ContinuedRow(comp, y, s), comp, xt.data() + (s - px0), e - s, v0, dv);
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
  if (same_surface_levels < -1)
    throw Error("blur.same_surface_levels: must be >= -1, got " + std::to_string(same_surface_levels));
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
  // Each part pixel counts by the fraction of it the parts cover (1 without a coverage image).
  thread_local Workspace ws;
  ws.ensure(radiance.size());
  const cv::Mat& coverage = coverage_in.empty() ? ws.ones_of(radiance.size()) : coverage_in;
  const int rows = radiance.rows, cols = radiance.cols;

  // The CoC's range over the parts (OpenCV's masked min and max run several pixels at a time).
  float coc_min = std::numeric_limits<float>::max(), coc_max = -coc_min;
  if (cv::countNonZero(part_mask) > 0) {
    double lo = 0.0, hi = 0.0;
    cv::minMaxLoc(signed_coc_px, &lo, &hi, nullptr, nullptr, part_mask);
    coc_min = static_cast<float>(lo), coc_max = static_cast<float>(hi);
  }
  LOUPE_CHECK(out.data == nullptr || (out.data != radiance.data && out.data != signed_coc_px.data),
              "defocus_blur: out must not be an input");
  out.create(radiance.size(), CV_32FC1);
  out.setTo(background);
  if (coc_min > coc_max) return;  // no part: the uniform background
  const int same_levels = options.same_surface_levels;
  Composite comp;
  comp.out = out, comp.cont = ws.cont, comp.cont_radiance = ws.cont_radiance, comp.cont_sigma = ws.cont_sigma;
  comp.uncovered = ws.uncovered, comp.background = background;
  comp.continued = same_levels >= 0;
  if (comp.continued) {
    for (cv::Mat* x : {&comp.cont, &comp.cont_radiance, &comp.cont_sigma}) x->setTo(0);
    comp.uncovered.setTo(1);
  }
  const std::vector<float> levels = make_levels(coc_min, coc_max, options);
  const int n_levels = static_cast<int>(levels.size());

  // Per pixel: the level just above its CoC (bin) and its tent weight towards that level.
  cv::Mat& bin = ws.bin;
  cv::Mat& weight = ws.weight;
  bin.setTo(-1);
  std::vector<int> x0(n_levels, cols), x1(n_levels, -1), y0(n_levels, rows), y1(n_levels, -1);
  // Per level and row: the columns of its members, and those of pixels whose nearest level it is.
  std::vector<std::vector<Span>> level_spans(n_levels, std::vector<Span>(rows)), top_spans = level_spans;
  std::vector<Span> row_members(n_levels);
  for (int r = 0; r < rows; ++r) {
    const float* c = signed_coc_px.ptr<float>(r);
    const std::uint8_t* m = part_mask.ptr<std::uint8_t>(r);
    std::int16_t* b = bin.ptr<std::int16_t>(r);
    float* w = weight.ptr<float>(r);
    std::fill(row_members.begin(), row_members.end(), Span{});
    int k = 0;  // the last level from levels[1] on that is >= the CoC, else 0; near the last pixel's
    for (int x = 0; x < cols; ++x) {
      if (!m[x]) continue;
      while (k > 0 && levels[k] < c[x]) --k;
      while (k + 1 < n_levels && levels[k + 1] >= c[x]) ++k;
      if (k + 1 == n_levels) {  // at (or beyond) the nearest level
        b[x] = static_cast<std::int16_t>(k - 1 >= 0 ? k - 1 : 0);
        w[x] = k - 1 >= 0 ? 0.0f : 1.0f;
        if (k - 1 >= 0) row_members[k - 1].add(x);
        row_members[k].add(x);
        top_spans[k][r].add(x);
        continue;
      }
      const float t = (c[x] - levels[k + 1]) / (levels[k] - levels[k + 1]);
      b[x] = static_cast<std::int16_t>(k);
      w[x] = std::clamp(t, 0.0f, 1.0f);
      row_members[k].add(x);
      row_members[k + 1].add(x);
      top_spans[w[x] < 1.0f ? k + 1 : k][r].add(x);
    }
    for (int j = 0; j < n_levels; ++j) {
      const Span& s = row_members[j];
      if (s.x1 < s.x0) continue;
      level_spans[j][r] = s;
      x0[j] = std::min(x0[j], s.x0), x1[j] = std::max(x1[j], s.x1);
      y0[j] = std::min(y0[j], r), y1[j] = std::max(y1[j], r);
    }
  }
  // A layer's work covers its members and everything nearer (which hides its continuation).
  for (int r = 0; r < rows; ++r) {
    Span nearer;
    for (int k = n_levels - 1; k >= 0; --k) {
      level_spans[k][r].add(nearer);
      nearer.add(top_spans[k][r]);
    }
  }

  // The widest blur in front of each level: how far behind nearer parts a layer must be
  // continued to be seen through their blurred silhouettes.
  std::vector<double> nearer_sigma(n_levels, 0.0);
  for (int k = n_levels - 2; k >= 0; --k)
    nearer_sigma[k] = std::max(nearer_sigma[k + 1], x1[k + 1] < 0 ? 0.0 : defocus_sigma_px(levels[k + 1], options.in_focus_sigma_px));

  // Layer k's blur, the fill's, and the area its work covers.
  const auto fill_sigma = [&](int k, double sigma) { return std::max({2.0 * sigma, 6.0, nearer_sigma[k]}); };
  const auto work_area = [&](int k, double sigma, double sigma_fill) {
    const int margin = static_cast<int>(std::ceil(3.0 * sigma + 3.0 * sigma_fill)) + 1;
    return cv::Rect(cv::Point(x0[k] - margin, y0[k] - margin), cv::Point(x1[k] + margin + 1, y1[k] + margin + 1)) &
           cv::Rect(0, 0, cols, rows);
  };
  // The bins' cells, when the layers wide enough to be made from them would otherwise look at
  // more than about twice the frame's pixels (the cells cost about one pass over them).
  double wide_area = 0.0;
  for (int k = 0; k < n_levels; ++k) {
    const double sigma = defocus_sigma_px(levels[k], options.in_focus_sigma_px);
    if (x1[k] >= 0 && sigma >= options.min_sigma_px && reduction(sigma) >= kBinCell)
      wide_area += work_area(k, sigma, fill_sigma(k, sigma)).area();
  }
  const bool use_bin_cells = wide_area > 2.0 * rows * cols;
  thread_local BinCells bin_cells;
  if (use_bin_cells) bin_cells.build(bin, weight, coverage, radiance, n_levels);

  for (int k = 0; k < n_levels; ++k) {  // back to front
    if (x1[k] < 0) continue;
    const double sigma = defocus_sigma_px(levels[k], options.in_focus_sigma_px);
    comp.sigma = static_cast<float>(sigma);
    const double sigma_fill = fill_sigma(k, sigma);  // >= 6: runs reduced
    const cv::Rect roi = work_area(k, sigma, sigma_fill);
    const int f = reduction(sigma);
    if (sigma >= options.min_sigma_px && f > 1) {
      coarse_layer(radiance, bin, weight, coverage, k, same_levels, sigma, sigma_fill, f, roi, level_spans[k],
                   use_bin_cells ? &bin_cells : nullptr, comp);
      continue;
    }
    // m: membership in layer k; n, ns: coverage by nearer layers beyond a depth jump and of the
    // same surface (which hide layer k's continuation).
    cv::Mat m = ws.m(roi), n = ws.n(roi), ns = ws.ns(roi), ml = ws.ml(roi);
    bool any_nearer = false, any_same = false;
    thread_local CellFill fill;
    fill.start(roi.size(), sigma_fill);
    for (int r = 0; r < roi.height; ++r) {
      const std::int16_t* b = bin.ptr<std::int16_t>(r + roi.y) + roi.x;
      const float* w = weight.ptr<float>(r + roi.y) + roi.x;
      const float* cv_ = coverage.ptr<float>(r + roi.y) + roi.x;
      const float* l = radiance.ptr<float>(r + roi.y) + roi.x;
      float* pm = m.ptr<float>(r);
      float* pn = n.ptr<float>(r);
      float* pns = ns.ptr<float>(r);
      float* pl = ml.ptr<float>(r);
      share_row(b, w, cv_, l, roi.width, k, same_levels, pm, pn, pns, pl, any_nearer, any_same);
      fill.add_row(r, pm, pl);
    }
    LayerImages layer;
    layer.a = m, layer.p = ml;
    if (any_nearer) {
      // Layer k continued behind the nearer pixels, fading out where it is far away.
      fill.finish();
      thread_local std::vector<float> fill_d, fill_dl;  // one row of the fill
      fill_d.resize(static_cast<std::size_t>(roi.width)), fill_dl.resize(fill_d.size());
      layer.a = ws.a(roi), layer.p = ws.p(roi);
      if (any_same) layer.c = ws.c(roi), layer.q = ws.q(roi);
      for (int r = 0; r < roi.height; ++r) {
        const float *pm = m.ptr<float>(r), *pn = n.ptr<float>(r), *pns = ns.ptr<float>(r), *pl = ml.ptr<float>(r);
        fill.row(r, fill_d.data(), fill_dl.data());
        const float *pd = fill_d.data(), *pdl = fill_dl.data();
        float *pa = layer.a.ptr<float>(r), *pp = layer.p.ptr<float>(r);
        float *pc = any_same ? layer.c.ptr<float>(r) : nullptr, *pq = any_same ? layer.q.ptr<float>(r) : nullptr;
        continue_row(pm, pl, pn, pns, pd, pdl, roi.width, pa, pp, pc, pq);
      }
    }
    if (sigma >= options.min_sigma_px && sigma >= 0.25) {  // below 0.25 px smooth() leaves it as it is
      // The tiles where the layer is non-zero.
      const int tx0 = roi.x >> kTileShift, ty0 = roi.y >> kTileShift;
      const int ntx = ((roi.x + roi.width - 1) >> kTileShift) - tx0 + 1;
      const int nty = ((roi.y + roi.height - 1) >> kTileShift) - ty0 + 1;
      std::vector<std::uint8_t> source(static_cast<std::size_t>(ntx) * nty, 0);
      for (int r = 0; r < roi.height; ++r) {
        const float *pa = layer.a.ptr<float>(r), *pp = layer.p.ptr<float>(r);
        const float* pc = layer.c.empty() ? nullptr : layer.c.ptr<float>(r);
        std::uint8_t* row = source.data() + static_cast<std::size_t>(((r + roi.y) >> kTileShift) - ty0) * ntx;
        for (int x = 0; x < roi.width; ++x)
          if (pa[x] != 0.0f || pp[x] != 0.0f || (pc && pc[x] != 0.0f)) row[((x + roi.x) >> kTileShift) - tx0] = 1;
      }
      layer.ba = ws.ba(roi), layer.bp = ws.bp(roi);
      if (!layer.c.empty()) layer.bc = ws.bc(roi), layer.bq = ws.bq(roi);
      blur_and_composite_on_tiles(layer, sigma, roi, source, ntx, nty, comp);
      continue;
    }
    for (int r = 0; r < roi.height; ++r) {
      const LayerRow row{layer.a.ptr<float>(r), layer.p.ptr<float>(r),
                         layer.c.empty() ? nullptr : layer.c.ptr<float>(r),
                         layer.q.empty() ? nullptr : layer.q.ptr<float>(r)};
      const int y = r + roi.y;
      lay_row(row, roi.width, out.ptr<float>(y) + roi.x, comp, y, roi.x);
    }
  }

  if (!comp.continued) return;
  // Continuation no layer took: on the parts it stands for the surface (it hides the seams between
  // levels), off them it is a silhouette pushed outwards, and the background shows. Within about
  // two of its blur sigmas inside a silhouette it is that too (a nearer level blurred wider
  // leaves it there); dropping it there in a ramp also spares a widely blurred silhouette a step
  // at the mask.
  cv::Mat& depth_in = ws.d;  // distance (px) from the nearest pixel off the parts
  cv::distanceTransform(part_mask, depth_in, cv::DIST_L2, cv::DIST_MASK_5);
  for (int r = 0; r < rows; ++r) {
    const float *C = comp.cont.ptr<float>(r), *Q = comp.cont_radiance.ptr<float>(r), *S = comp.cont_sigma.ptr<float>(r);
    const float *d = depth_in.ptr<float>(r), *cv_ = coverage.ptr<float>(r);
    const std::uint8_t* m = part_mask.ptr<std::uint8_t>(r);
    float* o = out.ptr<float>(r);
    for (int x = 0; x < cols; ++x) {
      if (C[x] <= 0.0f) continue;
      float drop = 1.0f;
      if (m[x]) {
        const float reach = 2.0f * S[x] / C[x] + 1.0f;
        drop = std::max(1.0f - cv_[x], std::max(0.0f, 1.0f - (d[x] - 0.5f) / reach));
      }
      o[x] -= drop * (Q[x] - C[x] * background);
    }
  }
}

}  // namespace loupe::hw
