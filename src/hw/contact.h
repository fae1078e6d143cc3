#pragma once
// Contact checks of the simulated bench, one rule per mating pair the papers assemble. Each
// rule looks at the true scene and says whether (and where) two parts touch. The geometry comes
// from the parts' datums plus the few dimensions the bench config gives (docs/bench-format.md).
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "core/json_reader.h"
#include "render/scene.h"

namespace loupe::hw {

// Paper 002: a cylindrical peg (datums `tip`, `back`) entering a hole whose entrance is the
// `hole_part`'s origin, axis its +Y, in an end face of radius face_radius_mm.
struct PegInHoleRule {
  std::string peg, hole_part;
  double peg_radius_mm = 0.04;
  double hole_radius_mm = 0.05;
  double hole_depth_mm = 1.5;
  double face_radius_mm = 1.0;
};

// Paper 000: the levers of `inner` (datums P1..Q3 on the levers' far faces, axis +Z) entering the
// grooves of `outer` (datums groove_1..3 on its top face, axis +Z, height from top_centre).
struct LeversInGroovesRule {
  std::string inner, outer;
  double bore_radius_mm = 0.6;   // outer's inner wall
  double core_radius_mm = 0.5;   // inner's helix crest
  double lever_length_mm = 4.0;  // levers run from inner's z = 0 to this
};

// A datum point of a moving part (the gripper tip, say) with a radius, kept out of the
// axis-aligned model-frame bounding boxes of other parts.
struct KeepOutRule {
  std::string part, datum;
  double radius_mm = 0.0;
  std::vector<std::string> obstacles;
};

using ContactRule = std::variant<PegInHoleRule, LeversInGroovesRule, KeepOutRule>;

// Reads one entry of a bench's "contacts" list; errors name the key.
ContactRule contact_rule_from_json(const JsonNode& node, const Scene& scene);

// The first contact found, described ("peg 'peg' touches 'rod': tip 12 um off the hole axis"),
// or nothing.
std::optional<std::string> find_contact(const std::vector<ContactRule>& rules, const Scene& scene);

// How far the peg's tip is inside the hole along its axis (mm; negative before the entrance).
double insertion_depth_mm(const PegInHoleRule& rule, const Scene& scene);

}  // namespace loupe::hw
