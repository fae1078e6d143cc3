// The calibration wizard's step 3 while the Jacobian calibration runs: a progress bar of the
// measured moves, and per axis the measured image change against the move commanded, one colour
// per feature (J1: the line angles in C1, C2, C3; J2/J3: the lever corners in C1, the tip corners
// in C2, C3). Each feature's points lie on a line through the origin whose slope is that entry of
// the Jacobian; points off it are the first moves of a run, which lose travel to backlash.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <imgui.h>

#include "core/units.h"
#include "ui/workstation_window.h"

namespace loupe::ui {
namespace {

const ImU32 kColours[] = {IM_COL32(255, 190, 40, 255), IM_COL32(40, 220, 255, 255), IM_COL32(255, 80, 255, 255),
                          IM_COL32(120, 255, 120, 255), IM_COL32(255, 120, 80, 255), IM_COL32(160, 160, 255, 255)};

void axis_plot(const std::string& axis, int index, const std::vector<calib::JacobianSample>& samples, bool rotation,
               const std::vector<const char*>& features) {
  // x: commanded (deg or um); y: change (deg or px).
  const double xs = rotation ? rad_to_deg(1.0) : 1000.0, ys = rotation ? rad_to_deg(1.0) : 1.0;
  double xmax = 1e-9, ymax = 1e-9;
  int n = 0;
  for (const auto& s : samples) {
    if (s.increment.size() <= index || s.increment(index) == 0) continue;
    ++n;
    xmax = std::max(xmax, std::abs(s.increment(index) * xs));
    for (Eigen::Index f = 0; f < s.feature_change.size(); ++f) ymax = std::max(ymax, std::abs(s.feature_change(f) * ys));
  }
  ImGui::Text("%s: %d moves, change (%s) against commanded (%s), full scale %.3g x %.3g", axis.c_str(), n,
              rotation ? "deg" : "px", rotation ? "deg" : "um", xmax, ymax);
  const float w = ImGui::GetContentRegionAvail().x, h = 64;
  const ImVec2 o = ImGui::GetCursorScreenPos();
  ImDrawList* dl = ImGui::GetWindowDrawList();
  dl->AddRectFilled(o, ImVec2(o.x + w, o.y + h), IM_COL32(25, 25, 30, 255));
  dl->AddLine(ImVec2(o.x, o.y + h / 2), ImVec2(o.x + w, o.y + h / 2), IM_COL32(90, 90, 90, 255));
  dl->AddLine(ImVec2(o.x + w / 2, o.y), ImVec2(o.x + w / 2, o.y + h), IM_COL32(90, 90, 90, 255));
  auto at = [&](double x, double y) {
    return ImVec2(static_cast<float>(o.x + w / 2 + 0.45 * w * x / xmax), static_cast<float>(o.y + h / 2 - 0.45 * h * y / ymax));
  };
  for (const auto& s : samples) {
    if (s.increment.size() <= index || s.increment(index) == 0) continue;
    for (Eigen::Index f = 0; f < s.feature_change.size() && f < 6; ++f) {
      const ImVec2 p = at(s.increment(index) * xs, s.feature_change(f) * ys);
      if (s.after_reversal) {
        dl->AddCircle(p, 3.0f, kColours[f], 8, 1.2f);  // lost travel to backlash: not fitted
      } else {
        dl->AddCircleFilled(p, 2.5f, kColours[f]);
      }
    }
  }
  float lx = o.x + 4;
  for (std::size_t f = 0; f < features.size() && f < 6; ++f) {
    dl->AddText(ImVec2(lx, o.y + 2), kColours[f], features[f]);
    lx += ImGui::CalcTextSize(features[f]).x + 10;
  }
  ImGui::Dummy(ImVec2(w, h + 2));
}

}  // namespace

void WorkstationWindow::draw_jacobian_live(const assembly::JacobianLiveShown& live) {
  char text[64];
  std::snprintf(text, sizeof text, "%d of %d moves measured", live.done, live.total);
  ImGui::ProgressBar(live.total > 0 ? static_cast<float>(live.done) / static_cast<float>(live.total) : 0.0f,
                     ImVec2(-1, 0), text);
  if (!ImGui::TreeNodeEx("image change against commanded move", ImGuiTreeNodeFlags_DefaultOpen)) return;
  for (std::size_t k = 0; k < live.rotation_axes.size(); ++k) {
    axis_plot(live.rotation_axes[k], static_cast<int>(k), live.rotation_samples, true, {"C1", "C2", "C3"});
  }
  for (std::size_t k = 0; k < live.translation_axes.size(); ++k) {
    axis_plot(live.translation_axes[k], static_cast<int>(k), live.translation_samples, false,
              {"C1 u", "C1 v", "C2 u", "C2 v", "C3 u", "C3 v"});
  }
  ImGui::TreePop();
}

}  // namespace loupe::ui
