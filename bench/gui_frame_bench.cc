// The operator window's UI thread (issue 13's performance targets), under Xvfb on llvmpipe: the
// time of one UI frame (events, draw, texture uploads, swap) with paper 002's three simulated
// cameras live at their full 2448 x 2050, and the frames from an Escape press to the motion
// layer's latched stop. Needs a display: run as
//   xvfb-run -a -s "-screen 0 1920x1080x24" build/bench/loupe_gui_frame_bench
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <vector>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "ui/gui_app.h"

namespace loupe::ui {
namespace {

std::unique_ptr<GuiApp> open_app(bool live = true) {
  GuiOptions o;
  o.workstation.bench.bench_file = std::filesystem::path(LOUPE_SOURCE_DIR) / "assets/benches/paper002.json";
  o.width = 1600;
  o.height = 1000;
  // The app's own frame-rate cap (GuiOptions::max_fps); the times below include its sleep.
  auto app = std::make_unique<GuiApp>(o);
  // Every camera has shown a frame before measuring.
  app->run_until([&] {
    const auto s = app->workstation().state();
    if (!s.ready) return false;
    for (const auto& cam : s.cameras) {
      if (!app->workstation().feed(cam).view) return false;
    }
    return true;
  }, 120);
  app->workstation().set_live(live);
  return app;
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[std::min(v.size() - 1, std::size_t(p * (v.size() - 1) + 0.5))];
}

// Arg 1: the three cameras live (the worker forming images meanwhile); 0: their last frames shown,
// the worker idle (the UI's own cost).
void BM_UiFrameThreeCameras(benchmark::State& state) {
  if (std::getenv("DISPLAY") == nullptr) {
    state.SkipWithError("no display: run under xvfb-run");
    return;
  }
  auto app = open_app(state.range(0) == 1);
  std::vector<double> ms;
  std::uint64_t frames_before = 0, frames_after = 0;
  for (const auto& cam : app->workstation().state().cameras) frames_before += app->workstation().feed(cam).view->frame_id;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    const auto a = std::chrono::steady_clock::now();
    app->frame();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count());
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const auto& cam : app->workstation().state().cameras) frames_after += app->workstation().feed(cam).view->frame_id;
  // The frame's own work (events to swap, without the cap's sleep), as the window records it.
  state.counters["work_p95_ms"] = app->window().frame_time_p95_ms();
  state.counters["period_p95_ms"] = percentile(ms, 0.95);
  state.counters["period_max_ms"] = percentile(ms, 1.0);
  // Camera frames shown per second, all three cameras together (bounded by the image formation).
  state.counters["camera_fps_total"] = double(frames_after - frames_before) / seconds;
}
BENCHMARK(BM_UiFrameThreeCameras)->Arg(1)->Arg(0)->Iterations(600)->Unit(benchmark::kMillisecond)->UseRealTime();

// Frames from the one in which Escape goes down to the one after which the fault is latched
// (1: the same frame), and the wall time of that.
void BM_EmergencyStopFromEscape(benchmark::State& state) {
  if (std::getenv("DISPLAY") == nullptr) {
    state.SkipWithError("no display: run under xvfb-run");
    return;
  }
  auto app = open_app();
  std::vector<double> frames, ms;
  for (auto _ : state) {
    app->driver().press_key(GLFW_KEY_ESCAPE);
    const auto a = std::chrono::steady_clock::now();
    int n = 0;
    while (!app->workstation().state().fault && n < 100) {
      app->frame();
      ++n;
    }
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count());
    frames.push_back(n);
    app->run_until([&] { return app->driver().idle(); }, 5);
    app->workstation().clear_fault();
    app->run_until([&] { return !app->workstation().state().fault; }, 10);
  }
  state.counters["frames_max"] = percentile(frames, 1.0);
  state.counters["latency_ms_max"] = percentile(ms, 1.0);
}
BENCHMARK(BM_EmergencyStopFromEscape)->Iterations(20)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace loupe::ui

BENCHMARK_MAIN();
