#pragma once
// Headless OpenGL 4.5 core context through EGL: the EGL device platform when a hardware GPU
// driver offers one, otherwise Mesa's surfaceless platform (llvmpipe on machines without a GPU).
#include <memory>
#include <string>

#include "render/gl_context.h"

namespace loupe {

enum class EglPlatform {
  kAuto,         // a hardware EGL device if any, else surfaceless
  kDevice,       // EGL_EXT_platform_device only (fails without a hardware device)
  kSurfaceless,  // EGL_MESA_platform_surfaceless only
};

// Parses "auto" | "device" | "surfaceless"; throws loupe::Error otherwise.
EglPlatform egl_platform_from_string(const std::string& name);

class EglContext : public GlContext {
 public:
  // Creates and makes current a context. Throws loupe::Error saying what failed (no EGL, no
  // platform, no OpenGL 4.5 core config) so that a missing context is never a crash.
  // The environment variable LOUPE_EGL_PLATFORM overrides kAuto.
  static std::unique_ptr<EglContext> create(EglPlatform platform = EglPlatform::kAuto);
  ~EglContext() override;
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  void make_current() override;
  std::string description() const override { return description_; }

 private:
  EglContext() = default;
  void* display_ = nullptr;
  void* context_ = nullptr;
  std::string description_;
};

}  // namespace loupe
