// The calibration wizard's kept views survive the window: written as JSON and read back into a
// wizard for the same camera and board, they give the same solve; a file for another board, or a
// malformed one, is refused with the reason and the views kept stay as they were.
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "assembly/intrinsics_wizard.h"
#include "core/error.h"

namespace loupe::assembly {
namespace {

IntrinsicsWizardOptions options() {
  IntrinsicsWizardOptions o;
  o.board.size = cv::Size(16, 9);
  o.board.square_mm = 0.2;
  return o;
}

// Views of the board projected through a known camera, as kept views in the wizard's JSON.
nlohmann::json projected_views(int n) {
  const cv::Matx33d k(8000, 0, 1224, 0, 8000, 1025, 0, 0, 1);
  const std::vector<cv::Point3f> board = options().board.object_points();
  nlohmann::json j;
  j["camera"] = "CCD-3";
  j["image_size"] = {2448, 2050};
  j["board"] = {{"inner_corners", {16, 9}}, {"square_mm", 0.2}};
  j["captured"] = n;
  for (int v = 0; v < n; ++v) {
    const cv::Vec3d r(0.25 * ((v % 2) ? 1 : -1), 0.2 * ((v / 2 % 2) ? 1 : -1), 0.1 * v);
    const cv::Vec3d t(-1.5 + 0.3 * v, -0.9 + 0.1 * v, 60);
    std::vector<cv::Point2f> image;
    cv::projectPoints(board, r, t, k, cv::noArray(), image);
    nlohmann::json jv;
    jv["name"] = "view " + std::to_string(v + 1);
    jv["time_s"] = v;
    jv["params"] = {0.1 * v, 0.5, 0.3, 0.1};
    for (const auto& p : board) jv["object_points_mm"].push_back({p.x, p.y, p.z});
    for (const auto& p : image) jv["image_points_px"].push_back({p.x, p.y});
    j["views"].push_back(jv);
  }
  return j;
}

TEST(IntrinsicsWizardViews, RoundTripAndSolveAgain) {
  IntrinsicsWizard w("CCD-3", cv::Size(2448, 2050), options());
  w.restore(projected_views(6), "views.json");
  ASSERT_EQ(w.views().size(), 6u);
  const IntrinsicsSolve a = w.solve();
  EXPECT_NEAR(a.run.calibration.camera_matrix(0, 0), 8000, 8);

  IntrinsicsWizard again("CCD-3", cv::Size(2448, 2050), options());
  again.restore(w.views_json(), "views.json");
  ASSERT_EQ(again.views().size(), 6u);
  EXPECT_EQ(again.views()[3].name, "view 4");
  EXPECT_DOUBLE_EQ(again.coverage().x.max, w.coverage().x.max);
  EXPECT_NEAR(again.solve().run.calibration.camera_matrix(0, 0), a.run.calibration.camera_matrix(0, 0), 1e-6);
}

TEST(IntrinsicsWizardViews, AnotherBoardOrAMalformedFileIsRefusedAndTheViewsStay) {
  IntrinsicsWizard w("CCD-3", cv::Size(2448, 2050), options());
  w.restore(projected_views(4), "views.json");
  nlohmann::json other = projected_views(5);
  other["board"]["square_mm"] = 1.0;
  try {
    w.restore(other, "views.json");
    ADD_FAILURE() << "views of another board were taken";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("views.json: board"), std::string::npos) << e.what();
  }
  nlohmann::json broken = projected_views(5);
  broken["views"][2].erase("image_points_px");
  EXPECT_THROW(w.restore(broken, "views.json"), Error);
  EXPECT_EQ(w.views().size(), 4u);
  // Numbers no int or float holds (libFuzzer: an image height of 20e50 was converted unchecked).
  nlohmann::json huge = projected_views(5);
  huge["image_size"][1] = 20e50;
  try {
    w.restore(huge, "views.json");
    ADD_FAILURE() << "an image height of 20e50 was taken";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("views.json: image_size[1]: expected an integer"), std::string::npos) << e.what();
  }
  nlohmann::json far = projected_views(5);
  far["views"][1]["image_points_px"][0][0] = 1e300;
  EXPECT_THROW(w.restore(far, "views.json"), Error);
  EXPECT_EQ(w.views().size(), 4u);
}

}  // namespace
}  // namespace loupe::assembly
