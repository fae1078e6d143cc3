#pragma once
// Synthetic input for the window's tests and demos: clicks at recorded widgets and key presses,
// fed through ImGui 1.86's io (MousePos, MouseDown[], KeysDown[], MouseWheel) between the GLFW
// backend's NewFrame and ImGui::NewFrame, one event phase per frame (move, press, release), so
// the widgets see exactly what a user's input gives them.
#include <deque>
#include <string>

#include "ui/widget_rects.h"

struct ImGuiIO;

namespace loupe::ui {

class InputDriver {
 public:
  // Queued actions, carried out in order, one phase per frame.
  void click(const std::string& widget_id);
  void click_at(float x, float y);
  void press_key(int glfw_key);
  void scroll_at(float x, float y, float wheel);
  // Press at (x0, y0), move to (x1, y1) over several frames with the button held, release there.
  void drag(float x0, float y0, float x1, float y1);
  bool idle() const { return actions_.empty(); }
  // The last click whose widget was not drawn (its ID), for the test's message.
  const std::string& missing_widget() const { return missing_; }

  // Applies this frame's phase; call after ImGui_ImplGlfw_NewFrame(). Until its first action it
  // does nothing (the real mouse and keyboard act as usual); after it, it keeps the mouse where
  // its last action left it, so that the X server's pointer (which another window on the same
  // server moves into and out of) never changes what is hovered between two actions.
  void apply(ImGuiIO& io, const WidgetRects& rects);

 private:
  struct Action {
    enum class Kind { kClick, kKey, kScroll, kDrag } kind = Kind::kClick;
    std::string widget;
    float x = 0, y = 0, wheel = 0;
    float x1 = 0, y1 = 0;  // a drag's end
    int key = 0;
    int phase = 0;
    int waited = 0;
  };
  std::deque<Action> actions_;
  std::string missing_;
  float last_x_ = 0, last_y_ = 0;
  bool has_pointer_ = false;  // an action has placed the mouse
};

}  // namespace loupe::ui
