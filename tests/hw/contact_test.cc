// Contacts on the simulated bench, end to end: stage moves through the motion layer, checked
// against the true geometry.
#include "hw/contact.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>

#include "core/units.h"
#include "hw/simulated_world.h"

namespace loupe::hw {
namespace {

using ::testing::HasSubstr;

std::filesystem::path bench_file(const std::string& name) {
  const char* dir = std::getenv("LOUPE_SOURCE_DIR");
  return std::filesystem::absolute(std::filesystem::path(dir != nullptr ? dir : ".") / "assets/benches" / name);
}

const PegInHoleRule& peg_rule(const BenchConfig& c) { return std::get<PegInHoleRule>(c.contacts.at(0)); }

// The peg tip's offset from the hole axis in the rod's frame (x, z), from the truth.
Eigen::Vector2d lateral_error(const SimulatedWorld& world) {
  const Scene s = world.true_scene();
  const SceneModel& peg = s.model("peg");
  const SceneModel& rod = s.model("rod");
  const Eigen::Vector3d tip = rod.world_from_model.inverse() * peg.world_from_model * peg.model->datum("tip").point;
  return {tip.x(), tip.z()};
}

// Brings the peg onto the hole axis using the truth (what the AR procedure will do from images).
void align_with_truth(SimulatedWorld& world, double residual_mm) {
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d e = lateral_error(world);
    world.motion().move_by("cx", -e.x() + residual_mm);
    world.motion().move_by("cz", -e.y());
    world.settle();
  }
}

TEST(Contact, AlignedPegEntersTheHole) {
  const BenchConfig config = load_bench_config(bench_file("paper002.json"));
  SimulatedWorld world(config);
  align_with_truth(world, 0.0);
  ASSERT_LT(lateral_error(world).norm(), 0.003);  // within the stages' 1 um steps and backlash
  const double before = insertion_depth_mm(peg_rule(config), world.true_scene());
  world.motion().move_by("cy", -before + 0.5);  // 0.5 mm into the hole
  world.settle();
  EXPECT_FALSE(world.contact()) << *world.contact();
  EXPECT_FALSE(world.motion().fault());
  EXPECT_NEAR(insertion_depth_mm(peg_rule(config), world.true_scene()), 0.5, 0.005);
}

TEST(Contact, PegOffTheAxisStopsAtTheFace) {
  const BenchConfig config = load_bench_config(bench_file("paper002.json"));
  SimulatedWorld world(config);
  align_with_truth(world, 0.030);  // 30 um off: more than the 10 um radial clearance
  const double before = insertion_depth_mm(peg_rule(config), world.true_scene());
  world.motion().move_by("cy", -before + 0.5);
  world.settle();
  ASSERT_TRUE(world.contact());
  EXPECT_THAT(*world.contact(), HasSubstr("off the hole axis"));
  ASSERT_TRUE(world.motion().fault());
  EXPECT_THAT(*world.motion().fault(), HasSubstr("contact: peg 'peg' touches 'rod'"));
  // Stopped at the face, not through it: within the 1 ms step at 1 mm/s.
  EXPECT_NEAR(insertion_depth_mm(peg_rule(config), world.true_scene()), 0.0, 0.002);
  EXPECT_THROW(world.motion().move_by("cy", 0.1), MotionRefused);  // latched until reset
}

TEST(Contact, MisalignedLeversHitTheTopOfTheTube) {
  // The example bench holds B tilted and turned over A: lowering it must end in a contact.
  const BenchConfig config = load_bench_config(bench_file("paper000.json"));
  SimulatedWorld world(config);
  world.motion().move_by("mz", -1.0);
  world.settle();
  ASSERT_TRUE(world.contact());
  EXPECT_THAT(*world.contact(), HasSubstr("touches"));
  const Scene s = world.true_scene();
  const double tip_z = (s.model("B").world_from_model * Eigen::Vector3d::Zero()).z();
  EXPECT_GT(tip_z, 29.9);  // stopped near A's top face at z = 30
}

TEST(Contact, AlignedLeversSlideIntoTheGrooves) {
  BenchConfig config = load_bench_config(bench_file("paper000.json"));
  config.truth = TruthDeviations{0, 0, 0, 0, 0, 0, 0, 0, 0};
  config.nominal.model("B").world_from_model = Eigen::Isometry3d(Eigen::Translation3d(0, 0, 30.5));
  SimulatedWorld world(config);
  world.motion().move_by("mz", -2.0);  // 1.5 mm into A
  world.settle();
  EXPECT_FALSE(world.contact()) << *world.contact();
  // 8 um sideways still fits the 10 um clearance; 15 um does not.
  world.motion().move_by("mx", 0.008);
  world.settle();
  EXPECT_FALSE(world.contact()) << *world.contact();
  world.motion().move_by("mx", 0.007);
  world.settle();
  ASSERT_TRUE(world.contact());
  EXPECT_THAT(*world.contact(), HasSubstr("lever"));
}

TEST(Contact, GripperKeptOutOfTheRod) {
  const BenchConfig config = load_bench_config(bench_file("paper002.json"));
  SimulatedWorld world(config);
  align_with_truth(world, 0.0);
  // Pushing 0.8 mm of peg fully in brings the gripper's jaws to the rod face.
  const double before = insertion_depth_mm(peg_rule(config), world.true_scene());
  world.motion().move_by("cy", -before + 1.0);
  world.settle();
  ASSERT_TRUE(world.contact());
  EXPECT_THAT(*world.contact(), HasSubstr("'gripper' (tip) touches 'rod'"));
}

TEST(Contact, RulesFromJsonNameBadKeys) {
  const Scene scene = load_bench_config(bench_file("paper002.json")).nominal;
  nlohmann::json j = {{"type", "peg_in_hole"}, {"peg", "peg"}, {"hole_part", "nothing"}};
  EXPECT_THROW(contact_rule_from_json(JsonNode(j, "b.json", "contacts[0]"), scene), Error);
  j = {{"type", "glue"}};
  try {
    contact_rule_from_json(JsonNode(j, "b.json", "contacts[0]"), scene);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("contacts[0].type"));
  }
}

}  // namespace
}  // namespace loupe::hw
