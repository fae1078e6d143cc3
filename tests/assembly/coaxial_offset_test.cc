#include "assembly/coaxial_offset.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace loupe::assembly {
namespace {

// A side camera like paper 002's CCD-2: 100 mm out along +X, looking along -X, world Y to the
// right (+u) and world Z up (-v), 12 um per px.
Camera side_camera() {
  Camera c;
  c.name = "side";
  c.width = 800;
  c.height = 600;
  PinholeIntrinsics k;
  k.fx = k.fy = 100.0 / 0.012;
  k.cx = 400;
  k.cy = 300;
  c.intrinsics = k;
  Eigen::Matrix3d r;
  r << 0, 1, 0, 0, 0, -1, -1, 0, 0;
  c.cam_from_world = Eigen::Isometry3d::Identity();
  c.cam_from_world.linear() = r;
  c.cam_from_world.translation() = -r * Eigen::Vector3d(100, 0, 0);
  return c;
}

struct Bar {
  double y_from, y_to;  // world Y range (mm)
  double z, radius;     // axis height and radius (mm)
  double top, bottom;   // grey levels at the top and bottom silhouettes (a linear ramp between)
};

// The rod (its face at y = 0) and the peg (its tip at y = -0.2) side by side, each pixel the exact
// area mean of the bars over it (edges anywhere in a pixel), blurred by 1 px and quantised to 8 bits.
cv::Mat side_view(const Camera& cam, const std::vector<Bar>& bars) {
  const PinholeIntrinsics& k = cam.pinhole();
  cv::Mat image(cam.height, cam.width, CV_32F, cv::Scalar(10.0));
  auto overlap = [](double lo, double hi, double a, double b) { return std::max(0.0, std::min(hi, b) - std::max(lo, a)); };
  for (const Bar& bar : bars) {
    // The bar's extent in pixels: u from Y, v from Z (v grows downwards); pixel i spans [i - 0.5, i + 0.5].
    const double u0 = k.cx + bar.y_from * k.fx / 100.0, u1 = k.cx + bar.y_to * k.fx / 100.0;
    const double v_top = k.cy - (bar.z + bar.radius) * k.fy / 100.0, v_bottom = k.cy - (bar.z - bar.radius) * k.fy / 100.0;
    for (int v = std::max(0, static_cast<int>(v_top) - 1); v <= std::min(cam.height - 1, static_cast<int>(v_bottom) + 1); ++v) {
      const double lo = std::max(v - 0.5, v_top), hi = std::min(v + 0.5, v_bottom);
      const double cv_ = overlap(v - 0.5, v + 0.5, v_top, v_bottom);
      if (cv_ <= 0) continue;
      // The linear ramp's mean over the covered part of the row (top at v_top, bottom at v_bottom).
      const double mid = 0.5 * (lo + hi), t = (v_bottom - mid) / (v_bottom - v_top);
      const double shade = bar.bottom + t * (bar.top - bar.bottom);
      for (int u = std::max(0, static_cast<int>(u0) - 1); u <= std::min(cam.width - 1, static_cast<int>(u1) + 1); ++u) {
        const double cover = cv_ * overlap(u - 0.5, u + 0.5, u0, u1);
        float& px = image.at<float>(v, u);
        px = static_cast<float>((1 - cover) * px + cover * shade);
      }
    }
  }
  cv::GaussianBlur(image, image, cv::Size(0, 0), 1.0);
  image.convertTo(image, CV_8U);
  return image;
}

CoaxialOffsetSearch search_for(const Camera& cam) {
  CoaxialOffsetSearch s;
  s.camera = cam;
  s.hole_centre = {0, 0, 0};
  s.hole_axis = {0, 1, 0};
  s.rod_radius_mm = 1.0;
  s.peg_tip = {0, -0.2, 0};  // predicted on the axis
  s.peg_axis = {0, 1, 0};
  s.peg_radius_mm = 0.04;
  s.across = {0, 0, 1};
  return s;
}

TEST(CoaxialOffset, MeasuresThePegsHeightAboveTheHoleAxisInASideView) {
  const Camera cam = side_camera();
  for (double dz_um : {-14.0, -3.0, 0.0, 5.0, 11.0}) {
    const double dz = dz_um / 1000;
    // Evenly lit: the midlines and the top silhouettes both give the offset.
    const cv::Mat image = side_view(cam, {{0.0, 3.0, 0.0, 1.0, 120, 120}, {-1.0, -0.2, dz, 0.04, 90, 90}});
    for (int side : {0, 1}) {
      CoaxialOffsetSearch s = search_for(cam);
      s.side = side;
      const CoaxialOffset o = measure_coaxial_offset(image, s);
      ASSERT_TRUE(o.ok()) << o.failure;
      EXPECT_NEAR(1000 * o.offset_mm, dz_um, 1.2) << "side " << side;
      EXPECT_NEAR(o.px_per_mm, 1000.0 / 12.0, 0.1);
      EXPECT_GE(o.sigma_mm, 0.1 * std::sqrt(2.0) / o.px_per_mm - 1e-12);  // the floor of 0.1 px per line
      EXPECT_LT(o.sigma_mm, 0.003);
    }
  }
}

TEST(CoaxialOffset, TheLitSilhouetteHoldsWhereTheShadedSideFadesIntoTheBackground) {
  // Lit from above: the peg's bottom is barely brighter than the background (12 against 10).
  const Camera cam = side_camera();
  const cv::Mat image = side_view(cam, {{0.0, 3.0, 0.0, 1.0, 150, 40}, {-1.0, -0.2, 0.006, 0.04, 90, 12}});
  CoaxialOffsetSearch s = search_for(cam);
  const CoaxialOffset mid = measure_coaxial_offset(image, s);
  s.side = 1;
  const CoaxialOffset o = measure_coaxial_offset(image, s);
  ASSERT_TRUE(o.ok()) << o.failure;
  // The midline follows the fading shaded side (14 um off here); the lit silhouettes, fitted as
  // blurred steps with a ramp inside, do not (their steepest fall lies 0.4 px outside).
  ASSERT_TRUE(mid.ok()) << mid.failure;
  EXPECT_GT(std::abs(1000 * mid.offset_mm - 6.0), 10.0);
  EXPECT_NEAR(1000 * o.offset_mm, 6.0, 1.5);
  // The blur fitted on the rod's edge: 1 px of blur, the pixel's width, and the 1 px smoothing.
  EXPECT_NEAR(o.edge_sigma_px, std::sqrt(1.0 + 1.0 / 12 + 1.0), 0.15);
}

TEST(CoaxialOffset, TheScaleComesFromTheRodsDiameterAsImaged) {
  // The camera believed 1.5 % off in focal length (a bench's is within 0.3 %): the rod's radius in
  // pixels from it would be 1.25 px off, 15 um of offset. Its silhouettes as imaged give it instead.
  const Camera cam = side_camera();
  const cv::Mat image = side_view(cam, {{0.0, 3.0, 0.0, 1.0, 150, 40}, {-1.0, -0.2, -0.008, 0.04, 90, 20}});
  Camera believed = cam;
  PinholeIntrinsics k = cam.pinhole();
  k.fx *= 1.015;
  k.fy *= 1.015;
  believed.intrinsics = k;
  CoaxialOffsetSearch s = search_for(believed);
  s.side = 1;
  const CoaxialOffset o = measure_coaxial_offset(image, s);
  ASSERT_TRUE(o.ok()) << o.failure;
  EXPECT_NEAR(o.rod_diameter_px, 2.0 / 0.012, 0.3);
  EXPECT_NEAR(o.px_per_mm, 1000.0 / 12.0, 0.15);
  EXPECT_NEAR(1000 * o.offset_mm, -8.0, 1.5);
  // Beyond 5 % the silhouettes found are not the rod's as believed: said so.
  k.fx = k.fy = cam.pinhole().fx * 1.08;
  believed.intrinsics = k;
  s = search_for(believed);
  s.side = 1;
  const CoaxialOffset far = measure_coaxial_offset(image, s);
  EXPECT_FALSE(far.ok());
  EXPECT_NE(far.failure.find("px apart"), std::string::npos) << far.failure;
}

TEST(CoaxialOffset, SaysWhatIsMissingAndRefusesBadDirections) {
  const Camera cam = side_camera();
  const cv::Mat rod_only = side_view(cam, {{0.0, 3.0, 0.0, 1.0, 120, 120}});
  const CoaxialOffset o = measure_coaxial_offset(rod_only, search_for(cam));
  EXPECT_FALSE(o.ok());
  EXPECT_NE(o.failure.find("peg's axis"), std::string::npos) << o.failure;

  CoaxialOffsetSearch bad = search_for(cam);
  bad.across = {0, 0, 2};
  EXPECT_THROW(measure_coaxial_offset(rod_only, bad), Error);
  bad = search_for(cam);
  bad.across = {1, 0, 0};  // along the view
  EXPECT_THROW(measure_coaxial_offset(rod_only, bad), Error);
}

}  // namespace
}  // namespace loupe::assembly
