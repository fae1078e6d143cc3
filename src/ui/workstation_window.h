#pragma once
// The operator's window, drawn with Dear ImGui each frame over the workstation model: the camera
// views (camera_view.h), the emergency stop, the stages, the procedure, the log and a status bar,
// in a fixed layout (1.86 has no docking) whose panes follow the window's size. Every widget a test
// presses records its rectangle by ID (widget_rects.h).
#include <deque>
#include <map>
#include <set>
#include <memory>
#include <string>
#include <vector>

#include "assembly/workstation.h"
#include "ui/camera_view.h"
#include "ui/view_textures.h"
#include "ui/widget_rects.h"

namespace loupe::ui {

class WorkstationWindow {
 public:
  explicit WorkstationWindow(assembly::Workstation& workstation) : ws_(workstation) {}

  // Draws one frame into a window of `width` x `height` screen pixels; reads the e-stop keys.
  void draw(float width, float height);
  WidgetRects& rects() { return rects_; }
  const WidgetRects& rects() const { return rects_; }
  // The UI thread's frame times (ms), newest last, for the status bar and the tests.
  void add_frame_time(double ms);
  double frame_time_p95_ms() const;

 private:
  void draw_views(const assembly::WorkstationState& s, float x, float y, float w, float h);
  void draw_side(const assembly::WorkstationState& s, float x, float y, float w, float h);
  void draw_estop(const assembly::WorkstationState& s);
  void draw_stages(const assembly::WorkstationState& s);
  void draw_procedure(const assembly::WorkstationState& s);
  void draw_pending(const assembly::ProcedureStatus& p, const assembly::WorkstationState& s);
  void draw_plots(const assembly::ProcedureStatus& p);
  void draw_replay(const assembly::WorkstationState& s);
  void draw_wizard_start(const assembly::WorkstationState& s);  // wizard_pane.cc
  void draw_wizard(const assembly::WorkstationState& s);
  void draw_virtual_wizard(const assembly::WorkstationState& s);  // virtual_wizard_pane.cc
  void draw_jacobian_live(const assembly::JacobianLiveShown& live);  // jacobian_live_plot.cc
  void draw_log(float x, float y, float w, float h);
  void draw_status(const assembly::WorkstationState& s, float x, float y, float w, float h);
  bool button(const char* label, const std::string& id, float width = 0);

  assembly::Workstation& ws_;
  ViewTextures textures_;
  WidgetRects rects_;
  std::vector<CameraView> views_;
  float opacity_ = 0.4f;
  std::map<std::string, int> step_choice_;       // per axis: index into the presets
  std::map<std::string, double> goto_value_;      // per axis, in um or deg
  std::set<std::string> goto_editing_;            // axes whose go-to field the operator changed
  std::vector<double> edit_;                      // the pending move's targets as edited (um or deg)
  int edit_for_step_ = -1;
  std::string edit_for_why_;
  int procedure_choice_ = 0;
  std::string advanced_after_;  // the finished run the choice last moved on from
  int log_level_ = 1;  // info
  std::string replay_folder_;
  std::string wizard_camera_;
  bool wizard_bench_board_ = true;  // else the operator's board below
  int wizard_corners_[2] = {9, 6};
  double wizard_square_mm_ = 1.0;
  std::optional<PixelReadout> readout_;
  std::string jog_camera_, jog_stage_;  // the keyboard jog's view and stage
  std::deque<double> frame_ms_;
};

}  // namespace loupe::ui
