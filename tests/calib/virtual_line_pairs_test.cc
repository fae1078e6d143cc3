// The pairs file of `loupe calib virtual` (calib/line_pairs.h): reading, writing, and the
// errors for too few pairs, degenerate segments and malformed documents.
#include "calib/line_pairs.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "core/error.h"

namespace loupe::calib {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

LinePairSet four_pairs() {
  LinePairSet s;
  for (int i = 0; i < 4; ++i) {
    LinePair p;
    p.image = {Eigen::Vector2d(10.0 * i, 5.0), Eigen::Vector2d(10.0 * i + 300.0, 40.0 + i)};
    p.model = {Eigen::Vector3d(i, 0.5, -1.0), Eigen::Vector3d(i, 8.5, -1.0 + 0.1 * i)};
    s.pairs.push_back(p);
  }
  s.check_points.push_back({Eigen::Vector2d(100.25, 200.5), Eigen::Vector3d(-3, 1, -1)});
  return s;
}

std::string error_of(const std::string& text) {
  const fs::path file = fs::temp_directory_path() / ("loupe_pairs_" + std::to_string(::getpid()) + ".json");
  std::ofstream(file) << text;
  std::string msg = "(no error)";
  try {
    load_line_pairs(file);
  } catch (const Error& e) {
    msg = e.what();
  }
  fs::remove(file);
  return msg;
}

TEST(LinePairsFile, RoundTrips) {
  const fs::path file = fs::temp_directory_path() / ("loupe_pairs_rt_" + std::to_string(::getpid()) + ".json");
  const LinePairSet a = four_pairs();
  save_line_pairs(a, file);
  const LinePairSet b = load_line_pairs(file);
  fs::remove(file);
  ASSERT_EQ(b.pairs.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(b.pairs[i].image[1], a.pairs[i].image[1]);
    EXPECT_EQ(b.pairs[i].model[0], a.pairs[i].model[0]);
  }
  ASSERT_EQ(b.check_points.size(), 1u);
  EXPECT_EQ(b.check_points[0].model, a.check_points[0].model);
}

TEST(LinePairsFile, CheckPointsAreOptional) {
  nlohmann::json j = line_pairs_to_json(four_pairs());
  j.erase("check_points");
  EXPECT_EQ(error_of(j.dump()), "(no error)");
}

TEST(LinePairsFile, ErrorsNameTheFileAndTheEntry) {
  LinePairSet three = four_pairs();
  three.pairs.pop_back();
  EXPECT_THAT(error_of(line_pairs_to_json(three).dump()), HasSubstr("3 line pairs given, the virtual calibration needs at least 4"));

  LinePairSet degenerate = four_pairs();
  degenerate.pairs[2].image[1] = degenerate.pairs[2].image[0] + Eigen::Vector2d(0.1, 0.0);
  EXPECT_THAT(error_of(line_pairs_to_json(degenerate).dump()), HasSubstr("pairs[2].image: degenerate segment"));

  LinePairSet degenerate_model = four_pairs();
  degenerate_model.pairs[1].model[1] = degenerate_model.pairs[1].model[0];
  EXPECT_THAT(error_of(line_pairs_to_json(degenerate_model).dump()), HasSubstr("pairs[1].model: degenerate segment"));

  EXPECT_THAT(error_of("{\"pairs\": [ {\"image\": [[1,2],[3,4]] "), HasSubstr("invalid JSON"));
  EXPECT_THAT(error_of("{\"points\": []}"), HasSubstr("pairs"));
  nlohmann::json j = line_pairs_to_json(four_pairs());
  j["pairs"][1]["image"][0] = {1.0, 2.0, 3.0};
  EXPECT_THAT(error_of(j.dump()), HasSubstr("pairs[1].image[0]"));
  j = line_pairs_to_json(four_pairs());
  j["pairs"][3]["model"] = {{0, 0, 0}};
  EXPECT_THAT(error_of(j.dump()), HasSubstr("pairs[3].model: expected two points"));
  j = line_pairs_to_json(four_pairs());
  j["check_points"][0]["model"] = "here";
  EXPECT_THAT(error_of(j.dump()), HasSubstr("check_points[0].model"));
}

}  // namespace
}  // namespace loupe::calib
