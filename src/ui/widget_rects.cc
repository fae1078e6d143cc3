#include "ui/widget_rects.h"

#include <imgui.h>

#include <algorithm>

namespace loupe::ui {

void WidgetRects::record_last_item(const std::string& id) {
  // A widget scrolled or clipped out of sight cannot be pressed: it is not recorded.
  if (!ImGui::IsItemVisible()) return;
  // Only its visible part (a child region may clip it): a press at its centre lands on it.
  const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
  const ImVec2 c0 = ImGui::GetWindowDrawList()->GetClipRectMin(), c1 = ImGui::GetWindowDrawList()->GetClipRectMax();
  const ScreenRect r{std::max(a.x, c0.x), std::max(a.y, c0.y), std::min(b.x, c1.x), std::min(b.y, c1.y)};
  if (r.x1 - r.x0 < 2 || r.y1 - r.y0 < 2) return;
  current_[id] = r;
}

std::optional<ScreenRect> WidgetRects::find(const std::string& id) const {
  const auto it = last_.find(id);
  if (it == last_.end()) return std::nullopt;
  return it->second;
}

}  // namespace loupe::ui
