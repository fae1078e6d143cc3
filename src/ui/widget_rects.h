#pragma once
// The rectangle of each widget the window drew this frame, by a stable ID ("jog+:X", "estop"),
// recorded as the UI draws (DESIGN.md, GUI tests): the test driver presses at them.
#include <map>
#include <optional>
#include <string>

namespace loupe::ui {

struct ScreenRect {
  float x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  float cx() const { return 0.5f * (x0 + x1); }
  float cy() const { return 0.5f * (y0 + y1); }
};

class WidgetRects {
 public:
  void begin_frame() { current_.clear(); }
  // Records ImGui's last item under `id`, when it is visible.
  void record_last_item(const std::string& id);
  void record(const std::string& id, const ScreenRect& rect) { current_[id] = rect; }
  void end_frame() { last_ = current_; }
  // From the last complete frame.
  std::optional<ScreenRect> find(const std::string& id) const;

 private:
  std::map<std::string, ScreenRect> current_, last_;
};

}  // namespace loupe::ui
