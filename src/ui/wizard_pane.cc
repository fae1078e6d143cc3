// The calibration wizard's pane: which cameras are calibrated (and how well), then for the chosen
// camera step 1, Zhang's intrinsics: the suggested target poses (placed by the simulated bench's
// holder, one at a time or all in turn), the capture decision of the last frame, ROS's coverage
// bars and the corner heat map, the kept views (select one to see its residual vectors over the
// view, drop it, undo), the Calibrate light with each criterion, the parameters with their
// sigmas, the advice on what the views cannot fix (apply it and solve again), and Save, which is
// offered only when the light is green.
#include <algorithm>
#include <cmath>
#include <imgui.h>

#include "ui/workstation_window.h"

namespace loupe::ui {
namespace {

void bar(const char* name, const calib::CoverageBar& b) {
  char text[64];
  std::snprintf(text, sizeof text, "%s %.0f %%", name, 100.0 * b.progress);
  const ImVec4 colour = b.progress >= 1.0 ? ImVec4(0.2f, 0.75f, 0.3f, 1) : ImVec4(0.85f, 0.6f, 0.15f, 1);
  ImGui::PushStyleColor(ImGuiCol_PlotHistogram, colour);
  ImGui::ProgressBar(static_cast<float>(b.progress), ImVec2(-1, 0), text);
  ImGui::PopStyleColor();
}

// The 10 x 10 corner counts as shaded cells, shaped like the image.
void heat_map(const cv::Mat& counts, cv::Size image, float width) {
  if (counts.empty() || image.width <= 0) return;
  const float height = width * image.height / image.width;
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const ImVec2 o = ImGui::GetCursorScreenPos();
  double most = 1;
  for (int r = 0; r < counts.rows; ++r) {
    for (int c = 0; c < counts.cols; ++c) most = std::max(most, static_cast<double>(counts.at<int>(r, c)));
  }
  const float cw = width / counts.cols, ch = height / counts.rows;
  for (int r = 0; r < counts.rows; ++r) {
    for (int c = 0; c < counts.cols; ++c) {
      const double f = counts.at<int>(r, c) / most;
      const ImU32 colour = counts.at<int>(r, c) == 0 ? IM_COL32(50, 20, 20, 255)
                                                      : IM_COL32(40, static_cast<int>(80 + 170 * f), 60, 255);
      dl->AddRectFilled(ImVec2(o.x + c * cw, o.y + r * ch), ImVec2(o.x + (c + 1) * cw - 1, o.y + (r + 1) * ch - 1),
                        colour);
    }
  }
  ImGui::Dummy(ImVec2(width, height));
}

}  // namespace

void WorkstationWindow::draw_wizard_start(const assembly::WorkstationState& s) {
  // Which cameras are calibrated, when and how well.
  for (const auto& cam : s.cameras) {
    const auto feed = ws_.feed(cam);
    ImGui::TextColored(feed.calibrated ? ImVec4(0.4f, 0.9f, 0.4f, 1) : ImVec4(0.9f, 0.7f, 0.3f, 1), "%s: %s", cam.c_str(),
                       feed.calibration_note.c_str());
  }
  if (wizard_camera_.empty() && !s.cameras.empty()) wizard_camera_ = s.cameras.back();
  ImGui::SetNextItemWidth(120);
  if (ImGui::BeginCombo("##wizard_camera", wizard_camera_.c_str())) {
    for (const auto& cam : s.cameras) {
      if (ImGui::Selectable(cam.c_str(), cam == wizard_camera_)) wizard_camera_ = cam;
    }
    ImGui::EndCombo();
  }
  rects_.record_last_item("wizard_camera");
  ImGui::SameLine();
  if (button("Calibrate...", "wizard_open")) {
    std::optional<calib::BoardSpec> board;
    if (!wizard_bench_board_) {
      board.emplace();
      board->size = cv::Size(wizard_corners_[0], wizard_corners_[1]);
      board->square_mm = wizard_square_mm_;
    }
    ws_.open_wizard(wizard_camera_, board);
  }
  ImGui::SameLine();
  if (button("Virtual camera...", "virtual_open")) ws_.open_virtual_wizard(wizard_camera_);
  // The board: the bench's chessboard scaled to the camera, or the operator's own.
  ImGui::Checkbox("the bench's chessboard", &wizard_bench_board_);
  rects_.record_last_item("wizard_bench_board");
  if (!wizard_bench_board_) {
    ImGui::SetNextItemWidth(90);
    ImGui::InputInt2("inner corners", wizard_corners_);
    rects_.record_last_item("wizard_corners");
    ImGui::SameLine();
    ImGui::SetNextItemWidth(80);
    ImGui::InputDouble("square mm", &wizard_square_mm_, 0, 0, "%.3f");
    rects_.record_last_item("wizard_square");
  }
}

void WorkstationWindow::draw_wizard(const assembly::WorkstationState& s) {
  const assembly::WizardStatus& w = *s.wizard;
  ImGui::TextColored(ImVec4(0.5f, 0.8f, 1, 1), "Calibration wizard: %s", w.camera.c_str());
  ImGui::SameLine();
  if (button("Close", "wizard_close")) ws_.close_wizard();
  ImGui::TextDisabled("Step 1 of 3: intrinsics (Zhang). Step 2: the virtual camera (paper 002's eye-in-hand");
  ImGui::TextDisabled("camera), once these are saved. Step 3: the Jacobian calibration among the procedures.");
  ImGui::TextWrapped("Target: %s. Saves into %s", w.board.c_str(), w.set_file.c_str());
  ImGui::Separator();

  // Captures.
  if (w.can_place) {
    if (button("Place next", "wizard_place")) ws_.wizard_place(std::min(w.suggestion + 1, w.suggestions - 1));
    ImGui::SameLine();
    bool on = w.auto_place;
    if (ImGui::Checkbox("Auto", &on)) ws_.wizard_auto(on);
    rects_.record_last_item("wizard_auto");
    ImGui::SameLine();
    ImGui::Text("pose %d of %d", w.suggestion + 1, w.suggestions);
    ImGui::SameLine();
  }
  if (button("Capture now", "wizard_capture")) ws_.wizard_capture();
  const ImVec4 decision_colour = w.refusal.empty() ? ImVec4(0.4f, 0.9f, 0.4f, 1) : ImVec4(0.95f, 0.7f, 0.3f, 1);
  ImGui::PushStyleColor(ImGuiCol_Text, decision_colour);
  ImGui::TextWrapped("%s", w.decision.c_str());  // the rule's message names the refusal itself
  ImGui::PopStyleColor();

  // Coverage and heat map side by side.
  ImGui::BeginGroup();
  ImGui::PushItemWidth(200);
  ImGui::BeginChild("bars", ImVec2(230, 110), false);
  bar("X", w.coverage.x);
  bar("Y", w.coverage.y);
  bar("Size", w.coverage.size);
  bar("Skew", w.coverage.skew);
  ImGui::EndChild();
  ImGui::PopItemWidth();
  ImGui::EndGroup();
  ImGui::SameLine();
  heat_map(w.heat_map, w.image_size, 130);

  // The kept views.
  ImGui::Text("%zu views kept", w.views.size());
  ImGui::SameLine();
  if (button("Undo", "wizard_undo")) ws_.wizard_undo();
  ImGui::BeginChild("wizard_views", ImVec2(-1, 110), true);
  double worst = 0;
  for (const auto& v : w.views) worst = std::max(worst, v.rms_px.value_or(0.0));
  for (std::size_t i = 0; i < w.views.size(); ++i) {
    const auto& v = w.views[i];
    const std::string id = std::to_string(i);
    const bool selected = w.selected_view == static_cast<int>(i);
    if (ImGui::Selectable((v.name + "##view" + id).c_str(), selected, 0, ImVec2(70, 0))) {
      ws_.wizard_select(selected ? -1 : static_cast<int>(i));
    }
    rects_.record_last_item("wizard_view:" + id);
    ImGui::SameLine();
    if (v.rms_px) {
      char text[32];
      std::snprintf(text, sizeof text, "%.3f px", *v.rms_px);
      ImGui::ProgressBar(static_cast<float>(*v.rms_px / std::max(worst, 1e-9)), ImVec2(150, 0), text);
    } else {
      ImGui::Text("X %.2f Y %.2f Size %.2f Skew %.2f", v.params.x, v.params.y, v.params.size, v.params.skew);
    }
    ImGui::SameLine();
    if (button("Drop", "wizard_drop:" + id)) ws_.wizard_drop(static_cast<int>(i));
  }
  ImGui::EndChild();

  // The solve.
  const bool ready = w.solve && w.solve->ready;
  const ImU32 light = !w.solve ? IM_COL32(110, 110, 110, 255) : ready ? IM_COL32(40, 220, 70, 255) : IM_COL32(230, 60, 50, 255);
  const ImVec2 c = ImGui::GetCursorScreenPos();
  ImGui::GetWindowDrawList()->AddCircleFilled(ImVec2(c.x + 9, c.y + 10), 8, light);
  ImGui::Dummy(ImVec2(20, 20));
  ImGui::SameLine();
  if (w.solving) {
    ImGui::Text("solving (Zhang, hold-out check)...");
  } else if (button("Calibrate", "wizard_solve")) {
    ws_.wizard_solve();
  }
  if (!w.error.empty()) ImGui::TextColored(ImVec4(1, 0.35f, 0.3f, 1), "%s", w.error.c_str());
  if (w.solve) {
    const auto& r = *w.solve;
    ImGui::TextWrapped("%s", r.reason.c_str());
    ImGui::Text("RMS %.3f px, options %s", r.rms_px, r.options.c_str());
    ImGui::Text("fx %.1f +- %.1f   fy %.1f +- %.1f", r.fx, r.sd_fx, r.fy, r.sd_fy);
    ImGui::Text("cx %.1f +- %.1f   cy %.1f +- %.1f", r.cx, r.sd_cx, r.cy, r.sd_cy);
    const char* names[] = {"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"};
    for (std::size_t i = 0; i < r.distortion.size() && i < 8; ++i) {
      if (i % 2 == 1) ImGui::SameLine(210);
      ImGui::Text("%s %.4g +- %.2g", names[i], r.distortion[i], i < r.sd_distortion.size() ? r.sd_distortion[i] : 0.0);
    }
    ImGui::TextWrapped("%s", r.hold_out.c_str());
    if (ImGui::TreeNode("criteria")) {
      for (const auto& cr : r.criteria) ImGui::TextWrapped("%s", cr.c_str());
      ImGui::TreePop();
    }
    for (std::size_t i = 0; i < r.advice.size(); ++i) {
      const std::string id = std::to_string(i);
      if (button("Apply", "wizard_advice:" + id)) ws_.wizard_apply_advice(static_cast<int>(i));
      ImGui::SameLine();
      ImGui::TextWrapped("%s: %s", r.advice[i].first.c_str(), r.advice[i].second.c_str());
    }
    if (ready) {
      if (button("Save into the calibration set", "wizard_save")) ws_.wizard_save();
    } else {
      ImGui::TextDisabled("Save: once the light is green");
    }
  }
  if (!w.saved.empty()) {
    ImGui::TextColored(ImVec4(0.4f, 0.9f, 0.4f, 1), "saved into %s", w.saved.c_str());
    if (button("Next: the virtual camera", "wizard_next")) ws_.open_virtual_wizard(w.camera);
  }
}

}  // namespace loupe::ui
