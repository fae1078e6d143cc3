#include "core/json_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"

namespace loupe {
namespace {

using ::testing::HasSubstr;

// A file in a fresh temporary folder, removed with the fixture.
class JsonReaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("loupe_json_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::filesystem::path write(const std::string& name, const std::string& text) {
    const auto path = dir_ / name;
    std::ofstream(path) << text;
    return path;
  }

  // Runs f, expects a loupe::Error and returns its message.
  template <typename F>
  static std::string error_of(F&& f) {
    try {
      f();
    } catch (const Error& e) {
      return e.what();
    }
    ADD_FAILURE() << "no loupe::Error thrown";
    return "";
  }

  std::filesystem::path dir_;
};

TEST_F(JsonReaderTest, MatrixErrorNamesFileAndKeyPath) {
  const auto file = write("scene.json", R"({"cameras": [
      {"K": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
      {"K": [[1, 2], [3, 4]]}]})");
  const JsonDocument doc(file);
  const JsonNode cameras = doc.root().at("cameras");
  EXPECT_EQ(cameras.size(), 2u);
  EXPECT_EQ(cameras.at(0).at("K").as_matrix(3, 3), Eigen::Matrix3d::Identity());
  const std::string msg = error_of([&] { cameras.at(1).at("K").as_matrix(3, 3); });
  EXPECT_THAT(msg, HasSubstr(file.string()));
  EXPECT_THAT(msg, HasSubstr("cameras[1].K"));
  EXPECT_THAT(msg, HasSubstr("expected 3x3"));
  // Wrong row length is reported the same way.
  const auto file2 = write("rows.json", R"({"K": [[1, 2, 3], [4, 5], [6, 7, 8]]})");
  const JsonDocument doc2(file2);
  EXPECT_THAT(error_of([&] { doc2.root().at("K").as_matrix(3, 3); }), HasSubstr("K: expected 3x3"));
}

TEST_F(JsonReaderTest, MissingKeysAndWrongTypesNameThePath) {
  const auto file = write("bench.json", R"({"stage": {"axes": [{"name": "x", "step_um": "one"}]},
                                            "flag": 3, "n": 1.5})");
  const JsonDocument doc(file);
  const JsonNode root = doc.root();
  std::string msg = error_of([&] { root.at("stage").at("limits"); });
  EXPECT_THAT(msg, HasSubstr(file.string() + ": stage.limits: missing required key"));
  msg = error_of([&] { root.at("stage").at("axes").at(0).at("step_um").as_double(); });
  EXPECT_THAT(msg, HasSubstr("stage.axes[0].step_um: expected a number, got string"));
  msg = error_of([&] { root.at("stage").at("axes").at(3); });
  EXPECT_THAT(msg, HasSubstr("stage.axes: index 3 out of range (size 1)"));
  EXPECT_THAT(error_of([&] { root.at("flag").as_bool(); }),
              HasSubstr("flag: expected true or false"));
  EXPECT_THAT(error_of([&] { root.at("n").as_int(); }), HasSubstr("n: expected an integer"));
  EXPECT_THAT(error_of([&] { root.at("flag").at("x"); }), HasSubstr("flag: expected an object"));
  EXPECT_THAT(error_of([&] { root.at("stage").as_doubles(); }),
              HasSubstr("stage: expected an array of numbers"));
  EXPECT_EQ(root.at("stage").at("axes").at(0).at("name").as_string(), "x");
  EXPECT_EQ(root.at("stage").at("axes").at(0).path(), "stage.axes[0]");
  EXPECT_EQ(root.at("flag").as_int(), 3);
  EXPECT_FALSE(root.find("nothing").has_value());
  EXPECT_TRUE(root.find("flag").has_value());
  EXPECT_DOUBLE_EQ(root.get_double("missing", 2.5), 2.5);
  EXPECT_DOUBLE_EQ(root.get_double("n", 2.5), 1.5);
}

TEST_F(JsonReaderTest, DoublesWithExpectedSize) {
  const auto file = write("v.json", R"({"v": [1, 2, 3], "w": [1, "a"]})");
  const JsonDocument doc(file);
  EXPECT_EQ(doc.root().at("v").as_doubles(3), (std::vector<double>{1, 2, 3}));
  EXPECT_THAT(error_of([&] { doc.root().at("v").as_doubles(2); }),
              HasSubstr("v: expected 2 numbers, got 3"));
  EXPECT_THAT(error_of([&] { doc.root().at("w").as_doubles(); }),
              HasSubstr("w[1]: expected a number"));
}

TEST_F(JsonReaderTest, SyntaxErrorAndMissingFileNameTheFile) {
  const auto bad = write("bad.json", "{\"a\": [1, 2,,]}");
  std::string msg = error_of([&] { JsonDocument doc(bad); });
  EXPECT_THAT(msg, HasSubstr(bad.string()));
  EXPECT_THAT(msg, HasSubstr("invalid JSON"));
  EXPECT_THAT(msg, HasSubstr("line 1"));
  const auto missing = dir_ / "nope.json";
  EXPECT_THAT(error_of([&] { JsonDocument doc(missing); }),
              HasSubstr(missing.string() + ": cannot open file"));
}

TEST_F(JsonReaderTest, ANumberNoDoubleHoldsIsInvalidJsonNamingTheFile) {
  // Found by fuzzing (tests/fuzz/): nlohmann's out_of_range escaped every loader as it was.
  const auto big = write("big.json", "{\"a\": 1e999}");
  const std::string msg = error_of([&] { JsonDocument doc(big); });
  EXPECT_THAT(msg, HasSubstr(big.string() + ": invalid JSON"));
  EXPECT_THAT(msg, HasSubstr("number overflow"));
}

TEST_F(JsonReaderTest, IsometryChecksRigidity) {
  const auto file = write("t.json", R"({
    "ok":      [[0, -1, 0, 1], [1, 0, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1]],
    "scaled":  [[2, 0, 0, 0], [0, 2, 0, 0], [0, 0, 2, 0], [0, 0, 0, 1]],
    "mirror":  [[-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]],
    "lastrow": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]})");
  const JsonDocument doc(file);
  const Eigen::Isometry3d t = doc.root().at("ok").as_isometry();
  EXPECT_EQ(t.translation(), Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(t * Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(1, 3, 3));
  EXPECT_THAT(error_of([&] { doc.root().at("scaled").as_isometry(); }),
              HasSubstr("scaled: expected a rigid transform"));
  EXPECT_THAT(error_of([&] { doc.root().at("mirror").as_isometry(); }), HasSubstr("reflection"));
  EXPECT_THAT(error_of([&] { doc.root().at("lastrow").as_isometry(); }),
              HasSubstr("last row must be [0, 0, 0, 1]"));
}

TEST_F(JsonReaderTest, WriteFileAtomically) {
  const auto file = dir_ / "out.json";
  write_file_atomically(file, "{\"a\": 1}");
  write_file_atomically(file, "{\"a\": 2}");
  const JsonDocument doc(file);
  EXPECT_EQ(doc.root().at("a").as_int(), 2);
  // Only the file itself is left: no temporary files.
  int count = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir_)) ++count;
  EXPECT_EQ(count, 1);
  EXPECT_THROW(write_file_atomically(dir_ / "no_such_dir" / "x.json", "{}"), Error);
}

}  // namespace
}  // namespace loupe
