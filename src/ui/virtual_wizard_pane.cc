// The calibration wizard's step 2 pane: paper 002's virtual camera of the eye-in-hand camera. The
// model edges with the image edge found near each (accept or drop each pair; pair one by hand by
// clicking its model edge in the view and dragging along its image edge), Calibrate, each
// step-wise stage's residual and Psi, the pose with Zhang's intrinsics held beside it, the pairs flagged over
// 3 sigma, the rank note, the check points against the truth on a simulated bench, and Save,
// offered only when the pairs fix Psi. The view draws the lines (camera_view.cc).
#include <imgui.h>

#include "ui/workstation_window.h"

namespace loupe::ui {

void WorkstationWindow::draw_virtual_wizard(const assembly::WorkstationState& s) {
  const assembly::VirtualWizardStatus& w = *s.virtual_wizard;
  ImGui::TextColored(ImVec4(0.5f, 0.8f, 1, 1), "Calibration wizard: %s", w.camera.c_str());
  ImGui::SameLine();
  if (button("Close", "wizard_close")) ws_.close_wizard();
  ImGui::TextDisabled("Step 2 of 3: the virtual camera (paper 002, eqs 9-12, step-wise alpha, beta, gamma)");
  ImGui::TextWrapped("Starts from: %s. Saves into %s", w.start.c_str(), w.set_file.c_str());
  ImGui::Separator();

  if (!w.have_frame) {
    ImGui::TextDisabled("waiting for a frame");
  } else if (button("Find pairs", "virtual_find")) {
    ws_.virtual_find_pairs();
  }
  ImGui::SameLine();
  ImGui::TextWrapped("%s", w.message.c_str());
  if (!w.error.empty()) ImGui::TextColored(ImVec4(1, 0.35f, 0.3f, 1), "%s", w.error.c_str());

  // The pairs: the model's edges, each with what was found near its prediction.
  ImGui::Text("%d pairs accepted", w.accepted);
  ImGui::BeginChild("virtual_pairs", ImVec2(-1, 190), true);
  for (std::size_t i = 0; i < w.pairs.size(); ++i) {
    const auto& p = w.pairs[i];
    const std::string id = std::to_string(i);
    bool on = p.accepted;
    if (!p.found) ImGui::BeginDisabled();
    if (ImGui::Checkbox(("##accept" + id).c_str(), &on)) ws_.virtual_accept(static_cast<int>(i), on);
    if (!p.found) ImGui::EndDisabled();
    rects_.record_last_item("virtual_accept:" + id);
    ImGui::SameLine();
    const bool picked = w.picked_edge == static_cast<int>(i);
    const ImVec4 colour = picked ? ImVec4(1, 0.4f, 1, 1)
                          : p.flagged ? ImVec4(1, 0.35f, 0.3f, 1)
                          : p.found   ? ImVec4(0.85f, 0.85f, 0.85f, 1)
                                      : ImVec4(0.6f, 0.6f, 0.6f, 1);
    ImGui::TextColored(colour, "%s", p.edge.c_str());
    ImGui::SameLine(210);
    if (p.found) {
      ImGui::Text("%s%+.1f px", p.manual ? "by hand, " : "", p.offset_px);
      if (p.residual_px) {
        ImGui::SameLine(330);
        ImGui::TextColored(p.flagged ? ImVec4(1, 0.35f, 0.3f, 1) : ImVec4(0.6f, 0.9f, 0.6f, 1), "h %.2f px%s",
                           *p.residual_px, p.flagged ? " > 3 sigma" : "");
      }
    } else {
      ImGui::TextDisabled("%s", p.in_view ? p.why.c_str() : "not in view");
    }
  }
  ImGui::EndChild();
  ImGui::TextDisabled("A pair by hand: click its model edge (amber) in the view, then drag along its edge.");

  // The solve.
  const bool ready = w.solve && w.solve->ready;
  const ImU32 light = !w.solve ? IM_COL32(110, 110, 110, 255) : ready ? IM_COL32(40, 220, 70, 255) : IM_COL32(230, 60, 50, 255);
  const ImVec2 c = ImGui::GetCursorScreenPos();
  ImGui::GetWindowDrawList()->AddCircleFilled(ImVec2(c.x + 9, c.y + 10), 8, light);
  ImGui::Dummy(ImVec2(20, 20));
  ImGui::SameLine();
  if (button("Calibrate", "virtual_solve")) ws_.virtual_solve();
  if (w.solve) {
    const auto& r = *w.solve;
    ImGui::TextWrapped("%s", r.reason.c_str());
    if (!r.rank_note.empty()) ImGui::TextColored(ImVec4(1, 0.6f, 0.2f, 1), "%s", r.rank_note.c_str());
    for (const auto& st : r.stages) {
      ImGui::Text("stage %-6s %2d it, h %.2f -> %.2f px", st.name.c_str(), st.iterations, st.rms_before_px, st.rms_after_px);
      if (ImGui::IsItemHovered()) ImGui::SetTooltip("Psi after it: %s", st.psi.c_str());
    }
    if (!r.stages.empty()) {
      ImGui::TextWrapped("Psi: %s", r.stages.back().psi.c_str());
      if (ImGui::TreeNode("sigmas")) {
        ImGui::TextWrapped("%s", r.sigmas.c_str());
        ImGui::TreePop();
      }
      ImGui::Text("step-wise h %.2f px; flagged over 3 x %.2f px (robust sigma of the one saved)", r.stepwise_rms_px,
                  r.sigma_px);
      ImGui::TextWrapped("%s; %.2f px from the step-wise one at the feature points", r.held.c_str(), r.solutions_apart_px);
    }
    if (!r.stages.empty()) ImGui::TextColored(ImVec4(0.5f, 0.8f, 1, 1), "%s", r.choice.c_str());
    if (r.check_saved_px) {
      ImGui::Text("check points against the truth: %.2f px saved (start %.2f, step-wise %.2f, held %.2f)", *r.check_saved_px,
                  *r.check_before_px, *r.check_stepwise_px, *r.check_held_px);
      if (ImGui::TreeNode("check points")) {
        for (const auto& cp : r.check_points) {
          ImGui::Text("%-18s %.2f -> %.2f px (held %.2f)", cp.name.c_str(), cp.before_px, cp.stepwise_px, cp.held_px);
        }
        ImGui::TreePop();
      }
    }
    if (ready) {
      if (button("Accept: save into the calibration set", "virtual_save")) ws_.virtual_save();
    } else {
      ImGui::TextDisabled("Save: once the pairs fix Psi");
    }
  }
  if (!w.saved.empty()) ImGui::TextColored(ImVec4(0.4f, 0.9f, 0.4f, 1), "saved into %s", w.saved.c_str());
}

}  // namespace loupe::ui
