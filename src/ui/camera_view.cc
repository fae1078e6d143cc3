#include "ui/camera_view.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <imgui.h>

namespace loupe::ui {
namespace {

ImTextureID tex(unsigned int name) { return reinterpret_cast<ImTextureID>(static_cast<std::uintptr_t>(name)); }

}  // namespace

std::optional<PixelReadout> CameraView::draw(assembly::Workstation& ws, const assembly::WorkstationState& st,
                                             ViewTextures& textures, WidgetRects& rects, float opacity, float width,
                                             float height) {
  const assembly::CameraFeedState feed = ws.feed(camera_);
  std::optional<PixelReadout> readout;
  ImGui::BeginChild(("view:" + camera_).c_str(), ImVec2(width, height), true,
                    ImGuiWindowFlags_NoScrollbar | ImGuiWindowFlags_NoScrollWithMouse);
  // Title line: camera, frame rate and age, calibration.
  const double age = feed.last_frame_s < 0 ? -1 : ws.now_s() - feed.last_frame_s;
  ImGui::Text("%s", camera_.c_str());
  ImGui::SameLine();
  if (age < 0) {
    ImGui::TextDisabled("no frame yet");
  } else {
    ImGui::Text("%.1f fps, frame age %.1f s", feed.fps, age);
  }
  ImGui::SameLine();
  if (feed.calibrated) {
    ImGui::TextColored(ImVec4(0.4f, 0.9f, 0.4f, 1), "calibrated");
  } else {
    ImGui::TextColored(ImVec4(1.0f, 0.7f, 0.2f, 1), "uncalibrated");
  }
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", feed.calibration_note.c_str());
  // The live registration of this camera's tracked part.
  {
    const auto it = st.track.find(camera_);
    if (st.tracking && it != st.track.end()) {
      const assembly::TrackStatus& t = it->second;
      if (t.lost) {
        ImGui::TextColored(ImVec4(1, 0.3f, 0.3f, 1), "track of %s LOST: %s", t.model.c_str(), t.lost_reason.c_str());
      } else {
        ImGui::TextColored(ImVec4(0.4f, 0.9f, 1, 1), "track %s: e_av %.2f px, %d it, %.0f ms (%d frames, %d lost)",
                           t.model.c_str(), t.e_av_px, t.iterations, t.ms, t.frames, t.lost_frames);
      }
    }
  }
  if (!feed.error.empty()) {
    ImGui::TextColored(ImVec4(1, 0.3f, 0.3f, 1), "no frames for %.1f s: %s", ws.now_s() - feed.error_since_s,
                       feed.error.c_str());
  }

  const ImVec2 origin = ImGui::GetCursorScreenPos();
  const ImVec2 avail = ImGui::GetContentRegionAvail();
  const float vw = std::max(16.0f, avail.x), vh = std::max(16.0f, avail.y);
  rects.record("view:" + camera_, {origin.x, origin.y, origin.x + vw, origin.y + vh});
  const float iw = float(feed.sensor.width), ih = float(feed.sensor.height);
  if (iw <= 0 || ih <= 0) {
    ImGui::EndChild();
    return readout;
  }
  const float fit = std::min(vw / iw, vh / ih);
  // A view left at "fit" follows its region when the layout changes (the wizard shows one camera).
  if (zoom_ > 0 && std::abs(zoom_ - fitted_) < 1e-6f && std::abs(fit - fitted_) > 1e-6f) zoom_ = 0;
  fitted_ = fit;
  if (zoom_ <= 0) {
    zoom_ = fit;
    centre_u_ = iw / 2;
    centre_v_ = ih / 2;
  }
  ImGui::InvisibleButton(("canvas:" + camera_).c_str(), ImVec2(vw, vh));
  const bool hovered = ImGui::IsItemHovered();
  ImGuiIO& io = ImGui::GetIO();
  // Screen position of pixel-edge coordinate (e_u, e_v): origin + view centre + zoom (e - centre).
  auto to_screen = [&](double eu, double ev) {
    return ImVec2(float(origin.x + vw / 2 + zoom_ * (eu - centre_u_)), float(origin.y + vh / 2 + zoom_ * (ev - centre_v_)));
  };
  auto to_edge = [&](ImVec2 s) {
    return std::pair<double, double>{centre_u_ + (s.x - origin.x - vw / 2) / zoom_, centre_v_ + (s.y - origin.y - vh / 2) / zoom_};
  };
  if (hovered && io.MouseWheel != 0) {
    // Zoom about the cursor: the image point under it stays under it.
    const auto [eu, ev] = to_edge(io.MousePos);
    const float z = std::clamp(zoom_ * std::pow(1.25f, io.MouseWheel), fit, kMaxZoom);
    centre_u_ = eu - (io.MousePos.x - origin.x - vw / 2) / z;
    centre_v_ = ev - (io.MousePos.y - origin.y - vh / 2) / z;
    zoom_ = z;
  }
  // The wizard's step 2 on this camera: a click picks a model edge, then a drag pairs it.
  const assembly::VirtualWizardStatus* step2 =
      st.virtual_wizard && st.virtual_wizard->camera == camera_ ? &*st.virtual_wizard : nullptr;
  const bool drawing_pair = step2 && step2->picked_edge >= 0;
  if (!drawing_pair && ImGui::IsItemActive() && ImGui::IsMouseDragging(ImGuiMouseButton_Left)) {
    centre_u_ -= io.MouseDelta.x / zoom_;
    centre_v_ -= io.MouseDelta.y / zoom_;
  }
  // Keep the view on the image.
  const double half_u = vw / 2 / zoom_, half_v = vh / 2 / zoom_;
  centre_u_ = half_u * 2 >= iw ? iw / 2 : std::clamp(centre_u_, half_u, iw - half_u);
  centre_v_ = half_v * 2 >= ih ? ih / 2 : std::clamp(centre_v_, half_v, ih - half_v);

  // Ask the worker for the visible part at its on-screen size.
  assembly::ViewWindow want;
  const int x0 = std::max(0, int(std::floor(centre_u_ - half_u))), y0 = std::max(0, int(std::floor(centre_v_ - half_v)));
  const int x1 = std::min(int(iw), int(std::ceil(centre_u_ + half_u))), y1 = std::min(int(ih), int(std::ceil(centre_v_ + half_v)));
  want.image_rect = cv::Rect(x0, y0, std::max(1, x1 - x0), std::max(1, y1 - y0));
  want.view_size = cv::Size(std::max(1, int(std::lround(want.image_rect.width * zoom_))),
                            std::max(1, int(std::lround(want.image_rect.height * zoom_))));
  ws.set_view_window(camera_, want);

  ImDrawList* dl = ImGui::GetWindowDrawList();
  dl->PushClipRect(origin, ImVec2(origin.x + vw, origin.y + vh), true);
  dl->AddRectFilled(origin, ImVec2(origin.x + vw, origin.y + vh), IM_COL32(20, 20, 24, 255));
  const ViewTexture& t = textures.update(camera_, feed.view);
  if (feed.view) {
    // Draw the frame where its window lies now (a frame made for an older zoom still fits).
    const cv::Rect& r = feed.view->window.image_rect;
    const ImVec2 a = to_screen(r.x, r.y), b = to_screen(r.x + r.width, r.y + r.height);
    dl->AddImage(tex(t.image), a, b);
    if (!feed.view->overlay.empty() && t.overlay != 0 && opacity > 0) {
      dl->AddImage(tex(t.overlay), a, b, ImVec2(0, 0), ImVec2(1, 1),
                   IM_COL32(255, 255, 255, int(std::lround(255 * std::clamp(opacity, 0.0f, 1.0f)))));
    }
    const double sx = double(b.x - a.x) / feed.view->window.view_size.width;
    const double sy = double(b.y - a.y) / feed.view->window.view_size.height;
    for (const auto& label : feed.view->labels) {
      const ImVec2 p(float(a.x + sx * (label.view_px.x() + 0.5)), float(a.y + sy * (label.view_px.y() + 0.5)));
      dl->AddCircleFilled(p, 3.0f, IM_COL32(80, 255, 80, 255));
      dl->AddText(ImVec2(p.x + 5, p.y - 7), IM_COL32(80, 255, 80, 255), label.text.c_str());
      if (hovered && std::hypot(io.MousePos.x - p.x, io.MousePos.y - p.y) < 8) {
        ImGui::SetTooltip("%s\n(%.4f, %.4f, %.4f) mm, world", label.text.c_str(), label.world_mm.x(), label.world_mm.y(),
                          label.world_mm.z());
      }
    }
  }
  // A click (no drag) measures the point under it; shift-click a second one. In the wizard's
  // step 2 it picks the model edge under it, and a drag along an image edge pairs the two.
  if (ImGui::IsItemDeactivated()) {
    const auto [eu, ev] = to_edge(io.MousePos);
    const Eigen::Vector2d at(eu - 0.5, ev - 0.5);
    if (io.MouseDragMaxDistanceSqr[0] < 9.0f) {
      if (step2) {
        ws.virtual_pick_edge(at);
      } else {
        ws.measure(camera_, at, io.KeyShift);
      }
    } else if (drawing_pair) {
      const auto [su, sv] = to_edge(io.MouseClickedPos[0]);
      ws.virtual_make_pair(Eigen::Vector2d(su - 0.5, sv - 0.5), at);
    }
  }
  if (drawing_pair && ImGui::IsItemActive() && ImGui::IsMouseDragging(ImGuiMouseButton_Left)) {
    dl->AddLine(io.MouseClickedPos[0], io.MousePos, IM_COL32(255, 80, 255, 255), 2.0f);
  }
  // Step 2's lines: each model edge as the start camera predicts it (amber; the picked one
  // magenta), the image edge paired with it (cyan, red when flagged, grey when dropped) and,
  // after a solve, the model edge through the calibrated camera (green).
  if (step2) {
    const auto& vw2 = *step2;
    auto line = [&](const std::array<Eigen::Vector2d, 2>& e, ImU32 colour, float width) {
      dl->AddLine(to_screen(e[0].x() + 0.5, e[0].y() + 0.5), to_screen(e[1].x() + 0.5, e[1].y() + 0.5), colour, width);
    };
    for (std::size_t i = 0; i < vw2.pairs.size(); ++i) {
      const auto& p = vw2.pairs[i];
      const bool picked = vw2.picked_edge == static_cast<int>(i);
      if (p.in_view) line(p.predicted, picked ? IM_COL32(255, 80, 255, 255) : IM_COL32(255, 190, 40, 200), picked ? 3.0f : 1.5f);
      if (p.found) {
        line(p.image, !p.accepted ? IM_COL32(150, 150, 150, 200) : p.flagged ? IM_COL32(255, 60, 50, 255) : IM_COL32(40, 220, 255, 230),
             2.0f);
      }
      if (vw2.solve && (p.after[1] - p.after[0]).norm() > 0) line(p.after, IM_COL32(80, 255, 80, 220), 1.5f);
    }
  }
  // The procedure's last measured feature lines: predicted (amber) beside detected (cyan).
  if (st.procedure) {
    for (const auto& f : st.procedure->feature_lines) {
      if (f.camera != camera_) continue;
      dl->AddLine(to_screen(f.predicted_p1.x() + 0.5, f.predicted_p1.y() + 0.5),
                  to_screen(f.predicted_p2.x() + 0.5, f.predicted_p2.y() + 0.5), IM_COL32(255, 190, 40, 200), 1.5f);
      if (f.found) {
        dl->AddLine(to_screen(f.found_p1.x() + 0.5, f.found_p1.y() + 0.5), to_screen(f.found_p2.x() + 0.5, f.found_p2.y() + 0.5),
                    IM_COL32(40, 220, 255, 230), 2.0f);
      }
    }
  }
  // The calibration wizard: the board's corners found in the last frame (green when it was kept,
  // amber when refused) and the selected view's residual vectors, 100 times their length.
  if (st.wizard && st.wizard->camera == camera_) {
    const auto& w = *st.wizard;
    const ImU32 colour = w.refusal.empty() ? IM_COL32(60, 230, 90, 255) : IM_COL32(255, 190, 40, 255);
    for (const auto& c : w.corners) dl->AddCircle(to_screen(c.x + 0.5, c.y + 0.5), 3.0f, colour, 8, 1.5f);
    if (w.solve && w.selected_view >= 0 && w.selected_view < static_cast<int>(w.solve->residuals.size())) {
      for (const auto& [at, r] : w.solve->residuals[static_cast<std::size_t>(w.selected_view)]) {
        const ImVec2 a = to_screen(at.x + 0.5, at.y + 0.5);
        const ImVec2 b = to_screen(at.x + 0.5 + 100.0 * r.x, at.y + 0.5 + 100.0 * r.y);
        dl->AddLine(a, b, IM_COL32(255, 80, 255, 255), 1.5f);
        dl->AddCircleFilled(a, 2.0f, IM_COL32(255, 80, 255, 255));
      }
    }
  }
  // The measured points of this camera.
  for (const auto* p : {&st.first_point, &st.second_point}) {
    if (!*p || (*p)->camera != camera_) continue;
    const ImVec2 c = to_screen((*p)->pixel.x() + 0.5, (*p)->pixel.y() + 0.5);
    const ImU32 colour = p == &st.first_point ? IM_COL32(255, 80, 255, 255) : IM_COL32(80, 200, 255, 255);
    dl->AddLine(ImVec2(c.x - 7, c.y), ImVec2(c.x + 7, c.y), colour, 2.0f);
    dl->AddLine(ImVec2(c.x, c.y - 7), ImVec2(c.x, c.y + 7), colour, 2.0f);
  }
  dl->PopClipRect();
  if (hovered) {
    const auto [eu, ev] = to_edge(io.MousePos);
    PixelReadout p;
    p.camera = camera_;
    p.u = int(std::floor(eu));  // pixel u covers edges [u, u + 1): its centre is u in OpenCV's convention
    p.v = int(std::floor(ev));
    if (feed.full && p.u >= 0 && p.v >= 0 && p.u < feed.full->cols && p.v < feed.full->rows) {
      p.grey = feed.full->channels() == 1 ? feed.full->at<unsigned char>(p.v, p.u) : feed.full->at<cv::Vec3b>(p.v, p.u)[1];
    }
    readout = p;
  }
  ImGui::EndChild();
  return readout;
}

}  // namespace loupe::ui
