// The `loupe` command line as a user runs it: on the committed example scenes and models, on bad
// input, headless and in a window (the window tests need a display: the test script runs ctest
// under xvfb-run).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "app/run_loupe.h"

#include <array>
#include <functional>
#include <sys/wait.h>
#include <unistd.h>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "render/distortion_warp.h"
#include "render/scene.h"

namespace loupe {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

using testing::CommandResult;

CommandResult run(const std::string& args, const std::string& env_prefix = "") {
  return testing::run_loupe(args, env_prefix);
}

fs::path source_dir() {
  const char* dir = std::getenv("LOUPE_SOURCE_DIR");
  return dir != nullptr ? fs::path(dir) : fs::path(LOUPE_SOURCE_DIR_FALLBACK);
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("loupe_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string scene002() const { return (source_dir() / "assets/scenes/paper002.json").string(); }
  // A copy of the paper-002 scene with `edit` applied, written next to the models it names.
  std::string edited_scene(const std::function<void(nlohmann::json&)>& edit) const {
    std::ifstream in(scene002());
    nlohmann::json j = nlohmann::json::parse(in);
    edit(j);
    const fs::path path = source_dir() / "assets/scenes" / (".test_" + std::to_string(::getpid()) + ".json");
    std::ofstream(path) << j.dump();
    written_.push_back(path);
    return path.string();
  }
  ~Cli() override {
    for (const auto& p : written_) fs::remove(p);
  }
  fs::path dir_;
  mutable std::vector<fs::path> written_;
};

TEST_F(Cli, HelpListsTheSubcommands) {
  const CommandResult r = run("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* sub : {"session", "render", "view", "model-info"}) EXPECT_THAT(r.output, HasSubstr(sub));
  // One main job, listed first; `session` says what it does, not that it is the main job.
  const std::size_t main_job = r.output.find("The main job:");
  ASSERT_NE(main_job, std::string::npos) << r.output;
  EXPECT_LT(main_job, r.output.find("  session "));
  EXPECT_THAT(r.output.substr(main_job, 40), HasSubstr("run"));
  EXPECT_EQ(r.output.find("The main job: render"), std::string::npos);
}

TEST_F(Cli, VersionNamesTheCommitItWasBuiltFrom) {
  const CommandResult r = run("--version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_THAT(r.output, ::testing::MatchesRegex("loupe [0-9]+\\.[0-9]+\\.[0-9]+ \\(git [0-9a-z-]+\\)\n"));
}

TEST_F(Cli, ADataFolderWithoutBenchesIsNamedBeforeAnythingRuns) {
  const fs::path empty = dir_ / "no_data";
  fs::create_directories(empty);
  const CommandResult r = run("session --out " + (dir_ / "s").string(), "env LOUPE_ASSET_DIR='" + empty.string() + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("LOUPE_ASSET_DIR=" + empty.string() + " holds no loupe data"));
  fs::remove_all(empty);
}

TEST_F(Cli, CompletionCoversEveryCommandAndItsOptions) {
  const CommandResult r = run("completion");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("complete -o default -F _loupe loupe"));
  EXPECT_THAT(r.output, HasSubstr("\"loupe calib intrinsics\") words=\"--help -h --images"));
  EXPECT_THAT(r.output, HasSubstr("\"loupe\") words=\"run gui calib"));
  EXPECT_EQ(r.output.find("man-page"), std::string::npos) << "the hidden man-page command leaked";
}

TEST_F(Cli, RenderWritesEveryOutputWhereTheCameraSeesIt) {
  const fs::path color = dir_ / "c.png", mask = dir_ / "m.png", depth = dir_ / "d.tiff",
                 ids = dir_ / "i.png", edges = dir_ / "e.png";
  const CommandResult r = run("render --scene " + scene002() + " --camera CCD-3 --out " + color.string() +
                    " --mask-out " + mask.string() + " --depth-out " + depth.string() + " --ids-out " +
                    ids.string() + " --edges-out " + edges.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const cv::Mat c = cv::imread(color.string(), cv::IMREAD_UNCHANGED);
  const cv::Mat m = cv::imread(mask.string(), cv::IMREAD_UNCHANGED);
  const cv::Mat d = cv::imread(depth.string(), cv::IMREAD_UNCHANGED);
  const cv::Mat i = cv::imread(ids.string(), cv::IMREAD_UNCHANGED);
  const cv::Mat e = cv::imread(edges.string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(c.size(), cv::Size(2448, 2050));
  EXPECT_EQ(c.type(), CV_8UC3);
  EXPECT_EQ(m.type(), CV_8UC1);
  EXPECT_EQ(d.type(), CV_32FC1);
  EXPECT_EQ(i.type(), CV_16UC1);
  EXPECT_EQ(e.type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero(m == 0) + cv::countNonZero(m == 255), m.total());  // binary

  // The hole centre lands on the rod, at the working distance, where the (distorted) camera puts it.
  const Scene scene = load_scene(scene002());
  const Camera& cam = scene.camera("CCD-3");
  const SceneModel& rod = scene.model("rod");
  const Eigen::Vector3d hole = rod.world_from_model * rod.model->datum("hole_centre").point;
  const Eigen::Vector2d px = cam.project(hole);
  const cv::Point p(static_cast<int>(std::lround(px.x())), static_cast<int>(std::lround(px.y())));
  EXPECT_EQ(m.at<std::uint8_t>(p), 255);
  const auto names = part_id_names(scene);
  EXPECT_EQ(names.at(i.at<std::uint16_t>(p)), "rod/rod");
  const double z = (cam.cam_from_world * hole).z();
  // Looking 45 deg into the 100 um hole, the ray meets the hole wall 0.05 / sin(45 deg) mm on.
  EXPECT_NEAR(d.at<float>(p), z + 0.05 / std::sqrt(0.5), 0.005);
}

TEST_F(Cli, BadScenesNameTheKey) {
  const fs::path out = dir_ / "x.png";
  CommandResult r = run("render --scene " + edited_scene([](nlohmann::json& j) { j["cameras"][2]["K"] = {{1, 2}, {3, 4}}; }) +
              " --camera CCD-3 --out " + out.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("cameras[2].K: expected 3x3"));
  r = run("render --scene " + edited_scene([](nlohmann::json& j) { j["models"][1]["path"] = "nowhere.glb"; }) +
          " --camera CCD-3 --out " + out.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("models[1].path"));
  EXPECT_THAT(r.output, HasSubstr("nowhere.glb"));
  r = run("render --scene " + scene002() + " --camera CCD-9 --out " + out.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("no camera named 'CCD-9' (available: CCD-1, CCD-2, CCD-3)"));
  const fs::path broken = dir_ / "broken.json";
  std::ofstream(broken) << "{\"models\": [";
  r = run("render --scene " + broken.string() + " --camera C --out " + out.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr(broken.string() + ": invalid JSON"));
  EXPECT_FALSE(fs::exists(out));  // nothing half-written
}

// A mutated file's bytes are quoted escaped (issue 16): raw 0xFF or an escape sequence from the
// file never reaches the terminal, valid UTF-8 does.
TEST_F(Cli, ErrorsQuoteAFilesBytesEscaped) {
  // A byte that is never UTF-8, then a terminal's clear-screen sequence inside a string.
  for (const std::string& content : {std::string("{\"name\": \"\xC2\xB5m\", \"models\": [\xff ]}"),
                                     std::string("{\"name\": \"a\x1b[2J\"}")}) {
    const fs::path mutated = dir_ / "mutated.json";
    std::ofstream(mutated, std::ios::binary) << content;
    const CommandResult r = run("render --scene " + mutated.string() + " --camera C --out " + (dir_ / "x.png").string());
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.output, HasSubstr(mutated.string() + ": invalid JSON"));
    // (the JSON parser names a control character itself: "<U+001B>")
    EXPECT_THAT(r.output, ::testing::AnyOf(HasSubstr("\\xFF"), HasSubstr("\\x1B"), HasSubstr("<U+001B>")));
    EXPECT_EQ(r.output.find('\xff'), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find('\x1b'), std::string::npos) << r.output;
  }
}

TEST_F(Cli, SessionRendersEveryCameraAndSaysWhere) {
  const CommandResult r = run("session --out " + (dir_ / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("[3/3] CCD-3"));
  std::ifstream in(dir_ / "out" / "session.json");
  const nlohmann::json summary = nlohmann::json::parse(in);
  ASSERT_EQ(summary["cameras"].size(), 3u);
  for (const auto& [name, cam] : summary["cameras"].items()) {
    for (const auto& [kind, path] : cam["files"].items()) {
      EXPECT_TRUE(fs::exists(path.get<std::string>())) << name << " " << kind;
      EXPECT_THAT(r.output, HasSubstr(path.get<std::string>()));
    }
    EXPECT_GT(cam["covered_px"].get<int>(), 10000) << name;
  }
  EXPECT_TRUE(fs::exists(dir_ / "out" / "overview.png"));
}

TEST_F(Cli, ModelInfoShowsDatumsAndRejectsHostileFiles) {
  CommandResult r = run("model-info " + (source_dir() / "assets/models/mating_rod.glb").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("datum hole_centre (point)"));
  const fs::path junk = dir_ / "junk.glb";
  std::ofstream(junk) << "glTF\x02\x00\x00\x00garbage";
  r = run("model-info " + junk.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr(junk.string()));
}

TEST_F(Cli, MissingContextIsAClearError) {
  // Where no GPU driver offers an EGL device, asking for one must fail with a reason.
  const CommandResult r = run("render --scene " + scene002() + " --camera CCD-1 --out " + (dir_ / "c.png").string() +
                    " --egl-platform device");
  if (r.exit_code != 0) {
    EXPECT_THAT(r.output, HasSubstr("no OpenGL context"));
  }
  const CommandResult no_display = run("view --scene " + scene002() + " --camera CCD-1 --frames 1", "env -u DISPLAY -u WAYLAND_DISPLAY");
  EXPECT_EQ(no_display.exit_code, 1);
  EXPECT_THAT(no_display.output, HasSubstr("no OpenGL window"));
}

TEST_F(Cli, GuiWithoutADisplaySaysHowToGetOne) {
  const CommandResult r = run("gui", "env -u DISPLAY -u WAYLAND_DISPLAY");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("DISPLAY"));
  EXPECT_THAT(r.output, HasSubstr("xvfb-run"));
}

TEST_F(Cli, WindowShowsWhatHeadlessRenders) {
  if (std::getenv("DISPLAY") == nullptr) GTEST_SKIP() << "no display (run under xvfb-run)";
  const fs::path shot = dir_ / "window.png", headless = dir_ / "headless.png";
  const CommandResult v = run("view --scene " + scene002() + " --camera CCD-3 --frames 3 --width 612 --screenshot " + shot.string());
  ASSERT_EQ(v.exit_code, 0) << v.output;
  EXPECT_THAT(v.output, HasSubstr("GLFW window"));
  const CommandResult h = run("render --ideal --scene " + scene002() + " --camera CCD-3 --out " + headless.string());
  ASSERT_EQ(h.exit_code, 0) << h.output;
  const cv::Mat window = cv::imread(shot.string());
  cv::Mat expected;
  cv::resize(cv::imread(headless.string()), expected, window.size(), 0, 0, cv::INTER_AREA);
  ASSERT_EQ(window.size(), cv::Size(612, 512));
  cv::Mat diff;
  cv::absdiff(window, expected, diff);
  EXPECT_LT(cv::mean(diff)[0], 6.0);  // same image, scaled by a blit instead of INTER_AREA
}

}  // namespace
}  // namespace loupe
