#include "ui/widget_rects.h"

#include <imgui.h>

namespace loupe::ui {

void WidgetRects::record_last_item(const std::string& id) {
  // A widget scrolled or clipped out of sight cannot be pressed: it is not recorded.
  if (!ImGui::IsItemVisible()) return;
  const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
  current_[id] = {a.x, a.y, b.x, b.y};
}

std::optional<ScreenRect> WidgetRects::find(const std::string& id) const {
  const auto it = last_.find(id);
  if (it == last_.end()) return std::nullopt;
  return it->second;
}

}  // namespace loupe::ui
