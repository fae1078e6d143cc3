#pragma once
// The line modality of the registration servo: model edges (3D segments, e.g. the block's front
// edges) paired with lines extracted from the image (tracking/line_extractor.h, paired by the
// procedure that knows which edge is which). Each pairing gives point-to-line features: points
// spread along the projected model segment and their signed distances to the observed line,
//   e = A u + B v + C   at s_o,   with interaction row (A, B) L_point.
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/line2d.h"
#include "tracking/registration_servo.h"

namespace loupe::tracking {

struct LinePairing {
  Eigen::Vector3d a_in_model{0, 0, 0}, b_in_model{0, 0, 0};  // model edge (mm)
  Line2d observed;       // image line, a^2 + b^2 = 1
  double weight = 1.0;   // e.g. the extractor's confidence
};

class LineModality : public RegistrationModality {
 public:
  // `points_per_line` >= 2 points from a to b (the end points included). Throws loupe::Error
  // for no pairing, a degenerate segment, an unnormalised line or a negative weight.
  LineModality(const Camera& camera, std::vector<LinePairing> pairings, int points_per_line = 5,
               std::string name = "lines");
  std::string name() const override { return name_; }
  // New lines for the next frame (same checks).
  void set_pairings(std::vector<LinePairing> pairings);
  void linearize(const LinearizationPoint& at, std::vector<FeatureRow>& rows) override;

 private:
  Camera camera_;
  std::vector<LinePairing> pairings_;
  int points_per_line_;
  std::string name_;
};

}  // namespace loupe::tracking
