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

// The rod (its face at y = 0) and the peg (its tip at y = -0.2) side by side, rendered at 4x4
// samples per pixel, averaged, blurred by 1 px and quantised to 8 bits.
cv::Mat side_view(const Camera& cam, const std::vector<Bar>& bars) {
  constexpr int kSub = 4;
  const PinholeIntrinsics& k = cam.pinhole();
  cv::Mat fine(cam.height * kSub, cam.width * kSub, CV_32F, cv::Scalar(10.0));
  for (int v = 0; v < fine.rows; ++v) {
    const double z = -((v + 0.5) / kSub - k.cy) * 100.0 / k.fy;
    for (int u = 0; u < fine.cols; ++u) {
      const double y = ((u + 0.5) / kSub - k.cx) * 100.0 / k.fx;
      for (const Bar& b : bars) {
        if (y < b.y_from || y > b.y_to || std::abs(z - b.z) > b.radius) continue;
        const double t = (z - b.z + b.radius) / (2 * b.radius);  // 0 at the bottom, 1 at the top
        fine.at<float>(v, u) = static_cast<float>(b.bottom + t * (b.top - b.bottom));
      }
    }
  }
  cv::Mat image;
  cv::resize(fine, image, cv::Size(cam.width, cam.height), 0, 0, cv::INTER_AREA);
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
    // Evenly lit: the midlines and the top silhouettes both give the offset, the top ones to the
    // 0.1-0.2 px their sub-pixel edges move by with where the edge falls in its pixel.
    const cv::Mat image = side_view(cam, {{0.0, 3.0, 0.0, 1.0, 120, 120}, {-1.0, -0.2, dz, 0.04, 90, 90}});
    for (int side : {0, 1}) {
      CoaxialOffsetSearch s = search_for(cam);
      s.side = side;
      const CoaxialOffset o = measure_coaxial_offset(image, s);
      ASSERT_TRUE(o.ok()) << o.failure;
      EXPECT_NEAR(1000 * o.offset_mm, dz_um, side == 0 ? 1.0 : 2.5) << "side " << side;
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
  // The midline follows the fading shaded side (14 um off here); the lit silhouettes keep within
  // the ramp's pull on the steepest fall (the header's sigma^2 x slope / step, about 0.4 px).
  ASSERT_TRUE(mid.ok()) << mid.failure;
  EXPECT_GT(std::abs(1000 * mid.offset_mm - 6.0), 10.0);
  EXPECT_NEAR(1000 * o.offset_mm, 6.0, 6.0);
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
