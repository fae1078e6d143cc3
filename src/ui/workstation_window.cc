#include "ui/workstation_window.h"

#include <algorithm>
#include <cmath>
#include <imgui.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "core/units.h"

namespace loupe::ui {
namespace {

constexpr float kSideWidth = 430.0f;
constexpr float kLogHeight = 170.0f;
constexpr float kStatusHeight = 26.0f;
constexpr float kReplayHeight = 265.0f;  // the replay and the calibration wizard's start
constexpr ImGuiWindowFlags kPaneFlags =
    ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoSavedSettings;

// Jog steps: 1, 10, 100 um; 0.01, 0.1, 1 deg.
const double kTranslationSteps_um[] = {1, 10, 100};
const double kRotationSteps_deg[] = {0.01, 0.1, 1};

bool is_rotation(const assembly::AxisState& a) { return a.kind == hw::AxisKind::kRotation; }
// Display units: um for translations, deg for rotations.
double to_display(const assembly::AxisState& a, double v) { return is_rotation(a) ? rad_to_deg(v) : 1000.0 * v; }
double from_display(const assembly::AxisState& a, double v) { return is_rotation(a) ? deg_to_rad(v) : v / 1000.0; }
const char* unit(const assembly::AxisState& a) { return is_rotation(a) ? "deg" : "um"; }

void place(float x, float y, float w, float h) {
  ImGui::SetNextWindowPos(ImVec2(x, y));
  ImGui::SetNextWindowSize(ImVec2(w, h));
}

}  // namespace

bool WorkstationWindow::button(const char* label, const std::string& id, float width) {
  const bool pressed = ImGui::Button((std::string(label) + "##" + id).c_str(), ImVec2(width, 0));
  rects_.record_last_item(id);
  return pressed;
}

void WorkstationWindow::add_frame_time(double ms) {
  frame_ms_.push_back(ms);
  while (frame_ms_.size() > 600) frame_ms_.pop_front();
}

double WorkstationWindow::frame_time_p95_ms() const {
  if (frame_ms_.empty()) return 0;
  std::vector<double> v(frame_ms_.begin(), frame_ms_.end());
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(std::ceil(0.95 * v.size())) - 1)];
}

void WorkstationWindow::draw(float width, float height) {
  rects_.begin_frame();
  const assembly::WorkstationState s = ws_.state();
  // The emergency stop on Escape and Space (Space only when no text field has the keyboard).
  ImGuiIO& io = ImGui::GetIO();
  if (ImGui::IsKeyPressed(GLFW_KEY_ESCAPE, false) || (!io.WantTextInput && ImGui::IsKeyPressed(GLFW_KEY_SPACE, false))) {
    ws_.emergency_stop("key pressed in the window");
  }
  if (!io.WantTextInput) {
    if (ImGui::IsKeyPressed(GLFW_KEY_E, false)) ws_.set_overlay_mode(assembly::OverlayMode::kEdges);
    if (ImGui::IsKeyPressed(GLFW_KEY_S, false)) ws_.set_overlay_mode(assembly::OverlayMode::kShaded);
    if (ImGui::IsKeyPressed(GLFW_KEY_O, false)) ws_.set_overlay_mode(assembly::OverlayMode::kOff);
    if (ImGui::IsKeyPressed(GLFW_KEY_T, false)) ws_.set_tracking(!s.tracking);
  }
  // Keyboard jog in the chosen camera's image: arrows move what it shows left, right, up, down;
  // PgUp / PgDn along its optical axis (towards / away). Ctrl: 1 um, plain: 10 um, Shift: 100 um.
  if (!io.WantTextInput && s.ready && !jog_camera_.empty() && !jog_stage_.empty()) {
    const double step_mm = io.KeyCtrl ? 0.001 : io.KeyShift ? 0.1 : 0.01;
    const std::pair<int, Eigen::Vector3d> keys[] = {
        {GLFW_KEY_RIGHT, {1, 0, 0}}, {GLFW_KEY_LEFT, {-1, 0, 0}},    {GLFW_KEY_DOWN, {0, 1, 0}},
        {GLFW_KEY_UP, {0, -1, 0}},   {GLFW_KEY_PAGE_UP, {0, 0, -1}}, {GLFW_KEY_PAGE_DOWN, {0, 0, 1}}};
    for (const auto& [key, dir] : keys) {
      if (ImGui::IsKeyPressed(key, true)) ws_.jog_in_view(jog_camera_, jog_stage_, dir, step_mm);
    }
  }
  if (views_.empty() && s.ready) {
    for (const auto& cam : s.cameras) views_.emplace_back(cam);
  }
  const float main_w = std::max(200.0f, width - kSideWidth), main_h = std::max(200.0f, height - kLogHeight - kStatusHeight);
  draw_views(s, 0, 0, main_w, main_h);
  draw_side(s, main_w, 0, width - main_w, height - kStatusHeight);
  draw_log(0, main_h, main_w, kLogHeight);
  draw_status(s, 0, height - kStatusHeight, width, kStatusHeight);
  rects_.end_frame();
}

void WorkstationWindow::draw_views(const assembly::WorkstationState& s, float x, float y, float w, float h) {
  place(x, y, w, h);
  ImGui::Begin("Cameras", nullptr, kPaneFlags | ImGuiWindowFlags_NoScrollbar | ImGuiWindowFlags_NoScrollWithMouse);
  if (!s.ready) {
    if (s.error.empty()) {
      ImGui::Text("Opening the bench...");
    } else {
      ImGui::TextColored(ImVec4(1, 0.3f, 0.3f, 1), "The bench could not be opened:");
      ImGui::TextWrapped("%s", s.error.c_str());
    }
    ImGui::End();
    return;
  }
  // Overlay controls.
  ImGui::SetNextItemWidth(160);
  ImGui::SliderFloat("overlay opacity", &opacity_, 0.0f, 1.0f, "%.2f");
  rects_.record_last_item("overlay_opacity");
  ImGui::SameLine();
  int mode = static_cast<int>(ws_.overlay_mode());
  const char* modes[] = {"shaded (S)", "edges (E)", "off (O)"};
  ImGui::SetNextItemWidth(130);
  if (ImGui::Combo("overlay", &mode, modes, 3)) ws_.set_overlay_mode(static_cast<assembly::OverlayMode>(mode));
  rects_.record_last_item("overlay_mode");
  ImGui::SameLine();
  bool tracking = s.tracking;
  if (ImGui::Checkbox("Track (T)", &tracking)) ws_.set_tracking(tracking);
  rects_.record_last_item("track");
  if (readout_) {
    ImGui::SameLine();
    if (readout_->grey >= 0) {
      ImGui::Text("%s  u %d  v %d  grey %d", readout_->camera.c_str(), readout_->u, readout_->v, readout_->grey);
    } else {
      ImGui::Text("%s  u %d  v %d", readout_->camera.c_str(), readout_->u, readout_->v);
    }
  }
  // The clicked points: part, world and part coordinates, and the distance between two.
  for (const auto* p : {&s.first_point, &s.second_point}) {
    if (!*p) continue;
    const auto& m = **p;
    if (!m.hit) {
      ImGui::Text("%s (%.1f, %.1f): no model there", m.camera.c_str(), m.pixel.x(), m.pixel.y());
      continue;
    }
    ImGui::Text("%s %s/%s  world (%.4f, %.4f, %.4f) mm  part (%.4f, %.4f, %.4f) mm", p == &s.first_point ? "A" : "B",
                m.model.c_str(), m.part.c_str(), m.world_mm.x(), m.world_mm.y(), m.world_mm.z(), m.model_mm.x(),
                m.model_mm.y(), m.model_mm.z());
  }
  if (s.first_point && s.second_point && s.first_point->hit && s.second_point->hit) {
    ImGui::Text("|AB| = %.2f um", 1000.0 * (s.second_point->world_mm - s.first_point->world_mm).norm());
  }
  // While the wizard runs only its camera is grabbed: it gets the whole area.
  std::vector<CameraView*> shown;
  for (auto& v : views_) {
    const std::string open = s.wizard ? s.wizard->camera : s.virtual_wizard ? s.virtual_wizard->camera : "";
    if (open.empty() || v.camera() == open) shown.push_back(&v);
  }
  // A grid of views: as many columns as fit the cameras best.
  const int n = static_cast<int>(shown.size());
  const ImVec2 avail = ImGui::GetContentRegionAvail();
  int best_cols = 1;
  float best = 0;
  for (int cols = 1; cols <= n; ++cols) {
    const int rows = (n + cols - 1) / cols;
    const float cw = avail.x / cols, ch = avail.y / rows;
    const float side = std::min(cw, ch * 1.2f);  // microscope frames are about 6:5
    if (side > best) {
      best = side;
      best_cols = cols;
    }
  }
  const int rows = (n + best_cols - 1) / best_cols;
  const float cw = avail.x / best_cols - 4, ch = avail.y / rows - 4;
  readout_.reset();
  for (int i = 0; i < n; ++i) {
    if (i % best_cols != 0) ImGui::SameLine();
    if (auto r = shown[static_cast<std::size_t>(i)]->draw(ws_, s, textures_, rects_, opacity_, cw, ch)) {
      readout_ = r;
      jog_camera_ = r->camera;  // the keyboard jog follows the view under the cursor
    }
  }
  ImGui::End();
}

void WorkstationWindow::draw_side(const assembly::WorkstationState& s, float x, float y, float w, float h) {
  place(x, y, w, h);
  ImGui::Begin("Bench", nullptr, kPaneFlags | ImGuiWindowFlags_NoScrollbar);
  draw_estop(s);
  if (s.ready && s.wizard) {
    ImGui::BeginChild("wizard", ImVec2(-1, -1), true);
    draw_wizard(s);
    ImGui::EndChild();
  } else if (s.ready && s.virtual_wizard) {
    ImGui::BeginChild("wizard", ImVec2(-1, -1), true);
    draw_virtual_wizard(s);
    ImGui::EndChild();
  } else if (s.ready) {
    // Stages above, the procedure below, each scrolling on its own so that the pending move's
    // buttons stay in sight whatever the number of axes.
    const float avail = ImGui::GetContentRegionAvail().y;
    ImGui::TextDisabled("Stages");
    ImGui::BeginChild("stages", ImVec2(-1, 0.38f * avail), true);
    draw_stages(s);
    ImGui::EndChild();
    ImGui::TextDisabled("Procedure");
    ImGui::BeginChild("procedure", ImVec2(-1, -kReplayHeight), true);
    draw_procedure(s);
    ImGui::EndChild();
    ImGui::BeginChild("replay", ImVec2(-1, -1), true);
    draw_replay(s);
    ImGui::Separator();
    draw_wizard_start(s);
    ImGui::EndChild();
  }
  ImGui::End();
}

void WorkstationWindow::draw_estop(const assembly::WorkstationState& s) {
  ImGui::PushStyleColor(ImGuiCol_Button, ImVec4(0.80f, 0.05f, 0.05f, 1));
  ImGui::PushStyleColor(ImGuiCol_ButtonHovered, ImVec4(0.95f, 0.10f, 0.10f, 1));
  ImGui::PushStyleColor(ImGuiCol_ButtonActive, ImVec4(1.0f, 0.2f, 0.2f, 1));
  if (ImGui::Button("EMERGENCY STOP  (Esc / Space)", ImVec2(-1, 48))) ws_.emergency_stop("button pressed in the window");
  rects_.record_last_item("estop");
  ImGui::PopStyleColor(3);
  if (s.fault) {
    ImGui::PushStyleColor(ImGuiCol_ChildBg, ImVec4(0.45f, 0.02f, 0.02f, 1));
    ImGui::BeginChild("fault", ImVec2(-1, 64), true);
    ImGui::TextWrapped("FAULT LATCHED: %s", s.fault->c_str());
    if (button("Clear fault", "clear_fault")) ws_.clear_fault();
    ImGui::EndChild();
    ImGui::PopStyleColor();
  }
}

void WorkstationWindow::draw_stages(const assembly::WorkstationState& s) {
  // Which stage the keyboard jogs (stages with translation axes).
  std::vector<std::string> movable;
  for (const auto& a : s.axes) {
    if (a.kind == hw::AxisKind::kTranslation && a.role != hw::StageRole::kGripper &&
        (movable.empty() || movable.back() != a.stage)) {
      movable.push_back(a.stage);
    }
  }
  if (!movable.empty()) {
    if (std::find(movable.begin(), movable.end(), jog_stage_) == movable.end()) {
      // By default the stage an operator moves by hand: paper 002's carrier, paper 000's manipulator.
      jog_stage_ = movable.front();
      for (const auto& a : s.axes) {
        if (a.role == hw::StageRole::kCarrier || a.role == hw::StageRole::kManipulator) {
          jog_stage_ = a.stage;
          break;
        }
      }
    }
    ImGui::SetNextItemWidth(170);
    if (ImGui::BeginCombo("keyboard jog", jog_stage_.c_str())) {
      for (const auto& m : movable) {
        if (ImGui::Selectable(m.c_str(), m == jog_stage_)) jog_stage_ = m;
      }
      ImGui::EndCombo();
    }
    rects_.record_last_item("jog_stage");
    ImGui::SameLine();
    ImGui::TextDisabled("in %s", jog_camera_.empty() ? "(hover a view)" : jog_camera_.c_str());
  }
  std::string stage;
  for (const auto& a : s.axes) {
    if (a.stage != stage) {
      stage = a.stage;
      ImGui::Separator();
      ImGui::Text("%s (%s)", stage.c_str(), hw::to_string(a.role));
    }
    ImGui::PushID(a.name.c_str());
    const double pos = to_display(a, a.status.position);
    ImGui::Text("%-6s %10.2f %s%s", a.name.c_str(), pos, unit(a), a.status.moving ? "  moving" : "");
    if (a.status.fault) {
      ImGui::SameLine();
      ImGui::TextColored(ImVec4(1, 0.3f, 0.3f, 1), "fault: %s", a.status.fault_reason.c_str());
    }
    // Soft limits as a bar.
    const bool bounded = a.limits.soft_max - a.limits.soft_min < 1e8;
    if (bounded) {
      const float f = float((a.status.position - a.limits.soft_min) / (a.limits.soft_max - a.limits.soft_min));
      char overlay[96];
      std::snprintf(overlay, sizeof(overlay), "%.0f .. %.0f %s", to_display(a, a.limits.soft_min),
                    to_display(a, a.limits.soft_max), unit(a));
      ImGui::ProgressBar(std::clamp(f, 0.0f, 1.0f), ImVec2(-1, 12), overlay);
    }
    // Jog: step preset, -, +.
    int& choice = step_choice_[a.name];
    const double* steps = is_rotation(a) ? kRotationSteps_deg : kTranslationSteps_um;
    char labels[3][24];
    for (int k = 0; k < 3; ++k) std::snprintf(labels[k], sizeof(labels[k]), "%g %s", steps[k], unit(a));
    const char* items[] = {labels[0], labels[1], labels[2]};
    ImGui::SetNextItemWidth(100);
    ImGui::Combo("##step", &choice, items, 3);
    rects_.record_last_item("step:" + a.name);
    ImGui::SameLine();
    if (button("-", "jog-:" + a.name, 28)) ws_.jog(a.name, -from_display(a, steps[choice]));
    ImGui::SameLine();
    if (button("+", "jog+:" + a.name, 28)) ws_.jog(a.name, from_display(a, steps[choice]));
    ImGui::SameLine();
    // The go-to field follows the axis's target until the operator edits it.
    double& g = goto_value_[a.name];
    if (!goto_editing_.count(a.name)) g = to_display(a, a.status.target);
    ImGui::SetNextItemWidth(110);
    ImGui::InputDouble("##goto", &g, 0, 0, "%.2f");
    if (ImGui::IsItemActive()) goto_editing_.insert(a.name);
    rects_.record_last_item("goto_value:" + a.name);
    ImGui::SameLine();
    if (button("Go", "goto:" + a.name)) {
      ws_.go_to(a.name, from_display(a, g));
      goto_editing_.erase(a.name);
    }
    if (a.role == hw::StageRole::kGripper) {
      // The jaws' opening: open to receive a peg, close on it (paper 002's 0.2 and 0.08 mm).
      if (button("Open jaws", "gripper_open:" + a.name)) ws_.go_to(a.name, 0.2);
      ImGui::SameLine();
      if (button("Close jaws", "gripper_close:" + a.name)) ws_.go_to(a.name, 0.08);
    }
    ImGui::PopID();
  }
}

void WorkstationWindow::draw_log(float x, float y, float w, float h) {
  place(x, y, w, h);
  ImGui::Begin("Log", nullptr, kPaneFlags);
  const char* levels[] = {"debug", "info", "warn", "error"};
  ImGui::SetNextItemWidth(100);
  ImGui::Combo("level", &log_level_, levels, 4);
  ImGui::BeginChild("log_lines");
  for (const auto& line : ws_.log_lines()) {
    if (static_cast<int>(line.level) < log_level_) continue;
    const ImVec4 colour = line.level >= LogLevel::kError ? ImVec4(1, 0.35f, 0.35f, 1)
                          : line.level == LogLevel::kWarn ? ImVec4(1, 0.8f, 0.3f, 1)
                                                          : ImVec4(0.85f, 0.85f, 0.85f, 1);
    ImGui::TextColored(colour, "%8.1f  %s", line.t_s, line.text.c_str());
  }
  if (ImGui::GetScrollY() >= ImGui::GetScrollMaxY() - 20) ImGui::SetScrollHereY(1.0f);
  ImGui::EndChild();
  ImGui::End();
}

void WorkstationWindow::draw_status(const assembly::WorkstationState& s, float x, float y, float w, float h) {
  place(x, y, w, h);
  ImGui::Begin("Status", nullptr, kPaneFlags | ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoScrollbar);
  ImGui::Text("%s (%s)", s.bench_name.c_str(), s.simulated ? "simulated" : "hardware");
  for (const auto& cam : s.cameras) {
    const assembly::CameraFeedState f = ws_.feed(cam);
    ImGui::SameLine();
    ImGui::TextColored(f.calibrated ? ImVec4(0.4f, 0.9f, 0.4f, 1) : ImVec4(1, 0.7f, 0.2f, 1), "| %s: %s", cam.c_str(),
                       f.calibration_note.c_str());
  }
  ImGui::SameLine();
  ImGui::Text("| UI p95 %.1f ms", frame_time_p95_ms());
  if (s.procedure && !s.procedure->session_dir.empty()) {
    ImGui::SameLine();
    ImGui::Text("| session %s", s.procedure->session_dir.c_str());
  }
  if (!s.message.empty()) {
    ImGui::SameLine();
    ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "| %s", s.message.c_str());
  }
  ImGui::End();
}

}  // namespace loupe::ui
