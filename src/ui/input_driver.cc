#include "ui/input_driver.h"

#include <imgui.h>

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

void InputDriver::apply(ImGuiIO& io, const WidgetRects& rects) {
  if (actions_.empty()) return;
  Action& a = actions_.front();
  // Where a click goes: its widget's centre in the last frame (a widget may appear a frame late).
  if (a.kind == Action::Kind::kClick && !a.widget.empty() && a.phase == 0) {
    const auto r = rects.find(a.widget);
    if (!r) {
      if (++a.waited > 30) {
        missing_ = a.widget;
        actions_.pop_front();
      }
      io.MousePos = ImVec2(last_x_, last_y_);
      return;
    }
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
