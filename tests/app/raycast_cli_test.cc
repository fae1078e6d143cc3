// `loupe raycast` as a user runs it on the paper-002 scene: pixels where CCD-3 (with its lens
// distortion) sees known points of the rod and the block give those points back in 3D; the hole
// centre's pixel looks into the hole; bad input fails naming it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/run_loupe.h"
#include "render/scene.h"

namespace loupe {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::CommandResult;
using testing::run_loupe;

fs::path source_dir() {
  const char* dir = std::getenv("LOUPE_SOURCE_DIR");
  return dir != nullptr ? fs::path(dir) : fs::path(LOUPE_SOURCE_DIR_FALLBACK);
}

class RaycastCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("loupe_raycastcli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    scene_file_ = (source_dir() / "assets/scenes/paper002.json").string();
    scene_ = load_scene(scene_file_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  Eigen::Vector3d datum_world(const std::string& model, const std::string& datum) const {
    const SceneModel& m = scene_.model(model);
    return m.world_from_model * m.model->datum(datum).point;
  }
  static std::string pixel_arg(const Eigen::Vector2d& px) {
    std::ostringstream s;
    s.precision(17);
    s << px.x() << "," << px.y();
    return s.str();
  }
  static Eigen::Vector3d vec(const nlohmann::json& j) { return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}; }

  fs::path dir_;
  std::string scene_file_;
  Scene scene_;
};

TEST_F(RaycastCli, GivesBackTheSurfacePointsCcd3SeesAtTheirPixels) {
  const Camera& ccd3 = scene_.camera("CCD-3");
  // Points on surfaces, from the datums: the middle of the block's front face (between corner_1
  // on its top edge and corner_6 on its bottom edge), a point of the rod's end face halfway
  // between the hole centre and the rim (edge_point_1), and the hole centre itself (in the air).
  const Eigen::Vector3d block_face = 0.5 * (datum_world("block", "corner_1") + datum_world("block", "corner_6"));
  const Eigen::Vector3d rod_face = 0.5 * (datum_world("rod", "hole_centre") + datum_world("rod", "edge_point_1"));
  const Eigen::Vector3d hole = datum_world("rod", "hole_centre");
  const Eigen::Vector2d corner_pixel(3, 3);  // sees no part (checked below)
  const std::string out = (dir_ / "hits.json").string();
  const CommandResult r =
      run_loupe("raycast --scene " + scene_file_ + " --camera CCD-3 --pixels \"" + pixel_arg(ccd3.project(block_face)) +
                ";" + pixel_arg(ccd3.project(rod_face)) + "; " + pixel_arg(ccd3.project(hole)) + ";" +
                pixel_arg(corner_pixel) + "\" --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("4 pixels, 3 hits -> " + out));
  std::ifstream in(out);
  const nlohmann::json doc = nlohmann::json::parse(in);
  const auto& hits = doc.at("hits");
  ASSERT_EQ(hits.size(), 4u);

  EXPECT_TRUE(hits[0]["hit"].get<bool>());
  EXPECT_EQ(hits[0]["model"], "block");
  EXPECT_EQ(hits[0]["part"], "block");
  EXPECT_LT((vec(hits[0]["point_world"]) - block_face).norm(), 1e-3);  // within 1 um
  EXPECT_LT((vec(hits[0]["point_model"]) - Eigen::Vector3d(0, 1, -2.5)).norm(), 1e-3);
  EXPECT_LT((vec(hits[0]["normal"]) - Eigen::Vector3d(0, -1, 0)).norm(), 1e-6);  // the front face faces -Y

  EXPECT_EQ(hits[1]["model"], "rod");
  EXPECT_LT((vec(hits[1]["point_world"]) - rod_face).norm(), 1e-3);
  const Eigen::Vector3d camera_centre = ccd3.cam_from_world.inverse().translation();
  EXPECT_NEAR(hits[1]["distance_mm"].get<double>(), (rod_face - camera_centre).norm(), 1e-3);

  // The hole is 100 um wide and 1.5 deep: its centre's ray goes in and ends on the hole's wall.
  EXPECT_EQ(hits[2]["model"], "rod");
  EXPECT_GT(hits[2]["distance_mm"].get<double>(), (hole - camera_centre).norm() + 0.01);
  const Eigen::Vector3d in_hole = vec(hits[2]["point_model"]);
  EXPECT_GT(in_hole.y(), 0.01);  // behind the end face, inside the rod
  EXPECT_LT(std::hypot(in_hole.x(), in_hole.z()), 0.0501);

  EXPECT_FALSE(hits[3]["hit"].get<bool>());
  EXPECT_EQ(hits[3].size(), 2u);  // "pixel" and "hit" only
  EXPECT_EQ(hits[3]["pixel"][0].get<double>(), 3.0);
}

TEST_F(RaycastCli, BadInputIsAnErrorThatNamesIt) {
  const std::string out = (dir_ / "hits.json").string();
  CommandResult r = run_loupe("raycast --scene " + scene_file_ + " --camera CCD-9 --pixels 1,2 --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--camera: scene has no camera named 'CCD-9' (available: CCD-1, CCD-2, CCD-3)"));
  r = run_loupe("raycast --scene " + scene_file_ + " --camera CCD-3 --pixels \"12,x\" --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--pixels: item 1 '12,x': 'x' is not a number"));
  r = run_loupe("raycast --scene " + scene_file_ + " --camera CCD-3 --pixels \"1,2;3\" --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--pixels: item 2 '3': expected u,v"));
  r = run_loupe("raycast --scene " + (dir_ / "none.json").string() + " --camera CCD-3 --pixels 1,2 --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("none.json"));
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace loupe
