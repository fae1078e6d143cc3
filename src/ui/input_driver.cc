#include "ui/input_driver.h"

#include <imgui.h>

#include <algorithm>
#include <cmath>

namespace loupe::ui {

void InputDriver::click(const std::string& widget_id) {
  Action a;
  a.kind = Action::Kind::kClick;
  a.widget = widget_id;
  actions_.push_back(a);
}

void InputDriver::click_at(float x, float y) {
  Action a;
  a.kind = Action::Kind::kClick;
  a.x = x;
  a.y = y;
  actions_.push_back(a);
}

void InputDriver::press_key(int glfw_key) {
  Action a;
  a.kind = Action::Kind::kKey;
  a.key = glfw_key;
  actions_.push_back(a);
}

void InputDriver::scroll_at(float x, float y, float wheel) {
  Action a;
  a.kind = Action::Kind::kScroll;
  a.x = x;
  a.y = y;
  a.wheel = wheel;
  actions_.push_back(a);
}

void InputDriver::drag(float x0, float y0, float x1, float y1) {
  Action a;
  a.kind = Action::Kind::kDrag;
  a.x = x0;
  a.y = y0;
  a.x1 = x1;
  a.y1 = y1;
  actions_.push_back(a);
}

void InputDriver::apply(ImGuiIO& io, const WidgetRects& rects) {
  if (actions_.empty()) {
    if (has_pointer_) io.MousePos = ImVec2(last_x_, last_y_);
    return;
  }
  has_pointer_ = true;
  Action& a = actions_.front();
  // Where a click goes: its widget's centre in the last frame (a widget may appear a frame late).
  // The press waits until the widget was drawn where the mouse already is: a layout that changed
  // between two frames would otherwise put the press on whatever took its place.
  if (a.kind == Action::Kind::kClick && !a.widget.empty() && a.phase <= 1) {
    const auto r = rects.find(a.widget);
    if (!r) {
      if (++a.waited > 30) {
        missing_ = a.widget;
        actions_.pop_front();
      }
      io.MousePos = ImVec2(last_x_, last_y_);
      a.phase = 0;
      return;
    }
    if (a.phase == 1 && (std::abs(r->cx() - a.x) > 0.5f || std::abs(r->cy() - a.y) > 0.5f)) a.phase = 0;
    a.x = r->cx();
    a.y = r->cy();
  }
  switch (a.kind) {
    case Action::Kind::kClick:
      last_x_ = a.x;
      last_y_ = a.y;
      io.MousePos = ImVec2(a.x, a.y);
      io.MouseDown[0] = a.phase == 1;
      if (++a.phase == 3) actions_.pop_front();
      break;
    case Action::Kind::kKey:
      io.MousePos = ImVec2(last_x_, last_y_);
      io.KeysDown[a.key] = a.phase == 0;
      if (++a.phase == 2) actions_.pop_front();
      break;
    case Action::Kind::kDrag: {
      // 0: over the start; 1: press; 2..9: move with the button held; 10: release at the end.
      constexpr int kMoves = 8;
      const float t = std::clamp(static_cast<float>(a.phase - 1) / kMoves, 0.0f, 1.0f);
      last_x_ = a.x + t * (a.x1 - a.x);
      last_y_ = a.y + t * (a.y1 - a.y);
      io.MousePos = ImVec2(last_x_, last_y_);
      io.MouseDown[0] = a.phase >= 1 && a.phase <= kMoves + 1;
      if (++a.phase == kMoves + 3) actions_.pop_front();
      break;
    }
    case Action::Kind::kScroll:
      last_x_ = a.x;
      last_y_ = a.y;
      io.MousePos = ImVec2(a.x, a.y);
      if (a.phase == 1) io.MouseWheel += a.wheel;
      if (++a.phase == 2) actions_.pop_front();
      break;
  }
}

}  // namespace loupe::ui
