// `loupe register` as a user runs it: an image rendered with the rod shifted off its scene pose
// (`loupe render` of a modified scene) is registered back from the scene pose; bad input gives a
// non-zero exit naming what is wrong.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <unistd.h>

#include "app/run_loupe.h"

namespace loupe {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path source_dir() {
  const char* dir = std::getenv("LOUPE_SOURCE_DIR");
  return dir != nullptr ? fs::path(dir) : fs::path(LOUPE_SOURCE_DIR_FALLBACK);
}

fs::path temp_dir() {
  const fs::path d = fs::temp_directory_path() / ("loupe_register_cli_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// The paper-002 scene with absolute model paths and the rod (and only the rod) moved by `shift`.
fs::path shifted_scene(const fs::path& dir, const std::array<double, 3>& shift) {
  const fs::path scenes = source_dir() / "assets/scenes";
  std::ifstream in(scenes / "paper002.json");
  nlohmann::json j = nlohmann::json::parse(in);
  for (auto& m : j["models"]) {
    m["path"] = (scenes / m["path"].get<std::string>()).lexically_normal().string();
    if (m["name"] == "rod")
      for (int i = 0; i < 3; ++i) m["world_from_model"][i][3] = m["world_from_model"][i][3].get<double>() + shift[static_cast<std::size_t>(i)];
  }
  const fs::path out = dir / "shifted.json";
  std::ofstream(out) << j.dump(1);
  return out;
}

TEST(RegisterCli, RegistersARenderedShiftedRodBack) {
  const fs::path dir = temp_dir();
  const std::array<double, 3> shift{0.025, 0.0, -0.02};  // 25 um in X, -20 um in Z: ~6 px
  const fs::path image = dir / "shifted.png";
  const auto render = testing::run_loupe("render --scene '" + shifted_scene(dir, shift).string() +
                                         "' --camera CCD-3 --out '" + image.string() + "'");
  ASSERT_EQ(render.exit_code, 0) << render.output;
  const fs::path result = dir / "result.json";
  const auto reg = testing::run_loupe("register --scene '" + (source_dir() / "assets/scenes/paper002.json").string() +
                                      "' --camera CCD-3 --image '" + image.string() + "' --model rod --out '" +
                                      result.string() + "'");
  ASSERT_EQ(reg.exit_code, 0) << reg.output;
  std::ifstream in(result);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_TRUE(j["converged"].get<bool>()) << j.dump(1).substr(0, 2000);
  EXPECT_FALSE(j["lost"].get<bool>());
  EXPECT_LT(j["e_av_px"].get<double>(), 0.3);
  EXPECT_GT(j["iterations"].get<int>(), 0);
  const auto& m = j["world_from_model"];
  ASSERT_EQ(m.size(), 4u);
  // The rod's hole centre is its origin: (0, -20, 0.04419) + shift. At 4 um/px a pixel is 4 um;
  // depth (along CCD-3's ray, 45 deg down in Y-Z) is the least certain direction.
  const double ex = m[0][3].get<double>() - (0.0 + shift[0]);
  const double ey = m[1][3].get<double>() - (-20.0 + shift[1]);
  const double ez = m[2][3].get<double>() - (0.04419 + shift[2]);
  EXPECT_LT(std::abs(ex), 0.002) << ex;
  // Along the ray one view sees depth only through the rod's apparent size: its 2 mm rim at 60 mm
  // grows by about 1 px per 120 um, so an e_av of 0.2-0.3 px allows some 30 um of depth.
  EXPECT_LT(std::abs(0.7071 * ey - 0.7071 * ez), 0.03) << ey << " " << ez;
  // Across the view ray (0, 0.707, -0.707) in Y-Z: well below a pixel.
  EXPECT_LT(std::abs(0.7071 * ey + 0.7071 * ez), 0.002) << ey << " " << ez;
  fs::remove_all(dir);
}

// The same shifted rod in CCD-3 and the side camera CCD-2 at once: CCD-2 looks along X, so it sees
// the rod's Y that CCD-3's 45-degree view confuses with Z; the depth along CCD-3's ray, some 30 um
// loose from CCD-3 alone, comes within half a CCD-2 pixel (12 um/px; measured 4.6 um, 3.3 with
// CCD-1 as well).
TEST(RegisterCli, RegistersTheRodInTwoCamerasAtOnce) {
  const fs::path dir = temp_dir();
  const std::array<double, 3> shift{0.025, 0.015, -0.02};
  const fs::path scene = shifted_scene(dir, shift);
  for (const char* camera : {"CCD-3", "CCD-2"}) {
    const auto render = testing::run_loupe("render --scene '" + scene.string() + "' --camera " + camera + " --out '" +
                                           (dir / (std::string(camera) + ".png")).string() + "'");
    ASSERT_EQ(render.exit_code, 0) << render.output;
  }
  const fs::path result = dir / "result.json";
  const auto reg = testing::run_loupe("register --scene '" + (source_dir() / "assets/scenes/paper002.json").string() +
                                      "' --camera CCD-3 --image '" + (dir / "CCD-3.png").string() +
                                      "' --camera CCD-2 --image '" + (dir / "CCD-2.png").string() +
                                      "' --model rod --out '" + result.string() + "'");
  ASSERT_EQ(reg.exit_code, 0) << reg.output;
  std::ifstream in(result);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_FALSE(j["lost"].get<bool>()) << j["lost_reason"];
  EXPECT_EQ(j["cameras"], nlohmann::json::array({"CCD-3", "CCD-2"}));
  EXPECT_FALSE(j.contains("camera"));
  EXPECT_GT(j["inliers_per_camera"]["CCD-3"].get<int>(), 20);
  EXPECT_GT(j["inliers_per_camera"]["CCD-2"].get<int>(), 20);
  const auto& m = j["world_from_model"];
  const double ex = m[0][3].get<double>() - (0.0 + shift[0]);
  const double ey = m[1][3].get<double>() - (-20.0 + shift[1]);
  const double ez = m[2][3].get<double>() - (0.04419 + shift[2]);
  std::printf("[register two cameras] error x %.2f, y %.2f, z %.2f um; along CCD-3's ray %.2f um\n", 1000 * ex, 1000 * ey,
              1000 * ez, 1000 * (0.7071 * ey - 0.7071 * ez));
  EXPECT_LT(std::abs(ex), 0.002) << ex;
  EXPECT_LT(std::abs(0.7071 * ey - 0.7071 * ez), 0.006) << ey << " " << ez;
  EXPECT_LT(std::abs(0.7071 * ey + 0.7071 * ez), 0.002) << ey << " " << ez;
  fs::remove_all(dir);
}

TEST(RegisterCli, BadInputNamesTheProblem) {
  const fs::path dir = temp_dir();
  const std::string scene = (source_dir() / "assets/scenes/paper002.json").string();
  const std::string out = (dir / "r.json").string();
  auto r = testing::run_loupe("register --scene '" + scene + "' --camera CCD-3 --image '" + (dir / "none.png").string() +
                              "' --model rod --out '" + out + "'");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("none.png"));
  // A small image: its size is not the camera's.
  const fs::path small = dir / "small.png";
  cv::imwrite(small.string(), cv::Mat(80, 100, CV_8UC1, cv::Scalar(100)));
  r = testing::run_loupe("register --scene '" + scene + "' --camera CCD-3 --image '" + small.string() +
                         "' --model rod --out '" + out + "'");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("100 x 80"));
  r = testing::run_loupe("register --scene '" + scene + "' --camera CCD-3 --image '" + small.string() +
                         "' --model nothing --out '" + out + "'");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("nothing"));
  r = testing::run_loupe("register --scene '" + scene + "' --camera CCD-9 --image '" + small.string() +
                         "' --model rod --out '" + out + "'");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("CCD-9"));
  r = testing::run_loupe("register --scene '" + scene + "' --camera CCD-3 --image '" + small.string() +
                         "' --model rod");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("--out"));
  r = testing::run_loupe("register --scene '" + scene + "' --camera CCD-3 --camera CCD-2 --image '" + small.string() +
                         "' --model rod --out '" + out + "'");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("give one --image per --camera"));
  EXPECT_FALSE(fs::exists(out));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace loupe
