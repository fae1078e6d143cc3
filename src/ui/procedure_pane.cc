// The procedure pane of the window: choose and run a procedure (Run, Step, Pause, Abort), its
// checklist with the current stage marked, the last estimate, the move it is about to command
// (accept, edit, reject) and the plots of each error against the control cycle.
#include <cmath>
#include <imgui.h>
#include <imgui_stdlib.h>
#include <map>

#include "core/units.h"
#include "ui/workstation_window.h"

namespace loupe::ui {
namespace {

const assembly::AxisState* find_axis(const assembly::WorkstationState& s, const std::string& name) {
  for (const auto& a : s.axes) {
    if (a.name == name) return &a;
  }
  return nullptr;
}

double to_display(const assembly::AxisState* a, double v) {
  return a && a->kind == hw::AxisKind::kRotation ? rad_to_deg(v) : 1000.0 * v;
}
double from_display(const assembly::AxisState* a, double v) {
  return a && a->kind == hw::AxisKind::kRotation ? deg_to_rad(v) : v / 1000.0;
}
const char* unit(const assembly::AxisState* a) { return a && a->kind == hw::AxisKind::kRotation ? "deg" : "um"; }

void show_json_numbers(const nlohmann::json& j, const std::string& prefix = "") {
  if (!j.is_object()) return;
  for (const auto& [k, v] : j.items()) {
    if (v.is_number()) {
      ImGui::Text("  %s%s = %.4g", prefix.c_str(), k.c_str(), v.get<double>());
    } else if (v.is_boolean()) {
      ImGui::Text("  %s%s = %s", prefix.c_str(), k.c_str(), v.get<bool>() ? "yes" : "no");
    } else if (v.is_string()) {
      ImGui::Text("  %s%s = %s", prefix.c_str(), k.c_str(), v.get<std::string>().c_str());
    }
  }
}

}  // namespace

void WorkstationWindow::draw_replay(const assembly::WorkstationState& s) {
  if (!s.replay) {
    // The session just run is the one an operator most likely wants to look back at.
    if (replay_folder_.empty() && s.procedure && !s.procedure->session_dir.empty()) {
      replay_folder_ = s.procedure->session_dir;
    }
    ImGui::SetNextItemWidth(260);
    ImGui::InputTextWithHint("##replay_folder", "session folder to replay", &replay_folder_);
    rects_.record_last_item("replay_folder");
    ImGui::SameLine();
    if (button("Replay", "replay_open") && !replay_folder_.empty()) ws_.open_replay(replay_folder_);
    return;
  }
  const assembly::ReplayStatus& r = *s.replay;
  ImGui::TextColored(ImVec4(0.5f, 0.8f, 1, 1), "Replay: frame %d of %d, %s", r.index + 1, r.frames, r.camera.c_str());
  ImGui::TextWrapped("%s", r.folder.c_str());
  ImGui::Text("%s / %s, cycle %d, bench time %.2f s", r.procedure.c_str(), r.stage.c_str(), r.step,
              r.bench_time_s.value_or(0.0));
  if (r.last_estimate.is_object()) {
    ImGui::Text("last estimate: %s", r.last_estimate.value("what", std::string()).c_str());
    show_json_numbers(r.last_estimate.value("errors", nlohmann::json::object()));
  }
  if (button("< Prev", "replay_prev")) ws_.replay_step(-1);
  ImGui::SameLine();
  if (button("Next >", "replay_next")) ws_.replay_step(+1);
  ImGui::SameLine();
  if (button("Close replay", "replay_close")) ws_.close_replay();
}

void WorkstationWindow::draw_procedure(const assembly::WorkstationState& s) {
  const bool active = s.procedure && !assembly::is_finished(s.procedure->state);
  if (!s.procedures.empty()) {
    std::vector<const char*> names;
    for (const auto& p : s.procedures) names.push_back(p.c_str());
    procedure_choice_ = std::clamp(procedure_choice_, 0, static_cast<int>(names.size()) - 1);
    ImGui::SetNextItemWidth(200);
    ImGui::Combo("##procedure", &procedure_choice_, names.data(), static_cast<int>(names.size()));
    rects_.record_last_item("procedure_choice");
  }
  // After a procedure succeeds the next one in the bench's order is chosen (paper 000: the
  // Jacobian calibration, then align000).
  if (s.procedure && s.procedure->state == assembly::ProcedureState::kSucceeded && advanced_after_ != s.procedure->session_dir + s.procedure->name) {
    advanced_after_ = s.procedure->session_dir + s.procedure->name;
    for (std::size_t i = 0; i + 1 < s.procedures.size(); ++i) {
      if (s.procedures[i] == s.procedure->name) procedure_choice_ = static_cast<int>(i + 1);
    }
  }
  const std::string chosen = s.procedures.empty() ? "" : s.procedures[procedure_choice_];
  if (!active) {
    ImGui::SameLine();
    if (button("Run", "proc_run")) ws_.start_procedure(chosen, false);
    ImGui::SameLine();
    if (button("Step", "proc_step")) ws_.start_procedure(chosen, true);
  } else {
    const auto& p = *s.procedure;
    ImGui::SameLine();
    if (p.step_mode) {
      if (button("Run", "proc_run")) ws_.set_step_mode(false);
    } else if (button("Step", "proc_step")) {
      ws_.set_step_mode(true);
    }
    ImGui::SameLine();
    if (p.state == assembly::ProcedureState::kPaused || p.paused) {
      if (button("Resume", "proc_resume")) ws_.resume_procedure();
    } else if (button("Pause", "proc_pause")) {
      ws_.pause_procedure();
    }
    ImGui::SameLine();
    if (button("Abort", "proc_abort")) ws_.abort_procedure();
  }
  if (!s.procedure) {
    ImGui::TextDisabled("No procedure has run yet.");
    return;
  }
  const auto& p = *s.procedure;
  const ImVec4 colour = p.state == assembly::ProcedureState::kSucceeded ? ImVec4(0.4f, 0.9f, 0.4f, 1)
                        : p.state == assembly::ProcedureState::kFailed || p.state == assembly::ProcedureState::kAborted
                            ? ImVec4(1, 0.35f, 0.35f, 1)
                            : ImVec4(0.9f, 0.9f, 0.9f, 1);
  ImGui::TextColored(colour, "%s: %s, %d cycles%s", p.name.c_str(), assembly::to_string(p.state), p.steps,
                     p.step_mode ? " (step mode)" : "");
  if (!p.reason.empty()) ImGui::TextWrapped("reason: %s", p.reason.c_str());
  if (!p.report.empty()) ImGui::TextWrapped("report: %s", p.report.c_str());
  // The calibration wizard's step 3: a finished Jacobian run is offered for the calibration set.
  if (!s.jacobians_summary.empty()) {
    ImGui::TextColored(ImVec4(0.5f, 0.8f, 1, 1), "Calibration wizard, step 3: the Jacobians (paper 000)");
    for (const auto& line : s.jacobians_summary) ImGui::TextWrapped("%s", line.c_str());
    if (button("Save the Jacobians into the calibration set", "save_jacobians")) ws_.save_jacobians();
  }
  if (!s.jacobians_saved.empty()) ImGui::TextColored(ImVec4(0.4f, 0.9f, 0.4f, 1), "Jacobians saved into %s", s.jacobians_saved.c_str());
  draw_pending(p, s);
  if (p.jacobian_live) draw_jacobian_live(*p.jacobian_live);  // below Save and the pending move
  if (!p.last_estimate.is_null()) {
    ImGui::Text("Estimate (cycle %d, %s):", p.last_estimate.value("step", 0),
                p.last_estimate.value("what", std::string()).c_str());
    show_json_numbers(p.last_estimate.value("errors", nlohmann::json::object()));
  }
  ImGui::Separator();
  // The checklist: done, current, to come.
  bool seen_current = false;
  for (const auto& stage : p.checklist) {
    const bool current = stage == p.stage;
    if (current) seen_current = true;
    const bool done = !seen_current || (current && p.state == assembly::ProcedureState::kSucceeded);
    if (current) {
      ImGui::TextColored(ImVec4(1, 0.85f, 0.2f, 1), "> %s", stage.c_str());
    } else if (done && !p.stage.empty()) {
      ImGui::TextColored(ImVec4(0.5f, 0.8f, 0.5f, 1), "  %s (done)", stage.c_str());
    } else {
      ImGui::TextDisabled("  %s", stage.c_str());
    }
  }
  draw_plots(p);
}

void WorkstationWindow::draw_pending(const assembly::ProcedureStatus& p, const assembly::WorkstationState& s) {
  if (!p.pending) {
    if (p.last_move) ImGui::TextDisabled("Last move: %s", p.last_move->why.c_str());
    return;
  }
  ImGui::Separator();
  const assembly::PendingMove& m = *p.pending;
  if (edit_for_step_ != m.step || edit_for_why_ != m.why || edit_.size() != m.targets.size()) {
    edit_.clear();
    for (const auto& [axis, target] : m.targets) edit_.push_back(to_display(find_axis(s, axis), target));
    edit_for_step_ = m.step;
    edit_for_why_ = m.why;
  }
  ImGui::TextColored(ImVec4(1, 0.85f, 0.2f, 1), "Pending move: %s", m.why.c_str());
  for (std::size_t i = 0; i < m.targets.size(); ++i) {
    const auto& [axis, target] = m.targets[i];
    const assembly::AxisState* a = find_axis(s, axis);
    const double from = a ? to_display(a, a->status.target) : 0;
    ImGui::PushID(static_cast<int>(i));
    ImGui::Text("%-6s %10.2f ->", axis.c_str(), from);
    ImGui::SameLine();
    ImGui::SetNextItemWidth(110);
    ImGui::InputDouble("##target", &edit_[i], 0, 0, "%.2f");
    rects_.record_last_item("move_target:" + axis);
    ImGui::SameLine();
    ImGui::Text("%s (by %+.2f)", unit(a), edit_[i] - from);
    ImGui::PopID();
  }
  if (button("Accept", "move_accept")) {
    assembly::AxisTargets edited;
    bool changed = false;
    for (std::size_t i = 0; i < m.targets.size(); ++i) {
      const assembly::AxisState* a = find_axis(s, m.targets[i].first);
      const double planned = to_display(a, m.targets[i].second);
      const double v = std::abs(edit_[i] - planned) < 1e-9 ? m.targets[i].second : from_display(a, edit_[i]);
      changed = changed || std::abs(edit_[i] - planned) >= 1e-9;
      edited.push_back({m.targets[i].first, v});
    }
    ws_.accept_move(changed ? std::optional(edited) : std::nullopt);
  }
  ImGui::SameLine();
  if (button("Reject", "move_reject")) ws_.reject_move("rejected in the window");
  ImGui::Separator();
}

void WorkstationWindow::draw_plots(const assembly::ProcedureStatus& p) {
  if (p.history.empty()) return;
  // One plot per error key, over the cycles that estimated it.
  std::map<std::string, std::vector<float>> series;
  for (const auto& h : p.history) {
    const auto it = h.find("errors");
    if (it == h.end() || !it->is_object()) continue;
    for (const auto& [k, v] : it->items()) {
      if (v.is_number()) series[k].push_back(v.get<float>());
    }
  }
  ImGui::Separator();
  for (const auto& [k, v] : series) {
    if (v.size() < 2) continue;
    char overlay[64];
    std::snprintf(overlay, sizeof(overlay), "%s: %.4g", k.c_str(), v.back());
    ImGui::PlotLines(("##plot" + k).c_str(), v.data(), static_cast<int>(v.size()), 0, overlay, FLT_MAX, FLT_MAX,
                     ImVec2(ImGui::GetContentRegionAvail().x, 44));
  }
}

}  // namespace loupe::ui
