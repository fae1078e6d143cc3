#include "render/egl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstdlib>
#include <cstring>
#include <vector>

#include "core/error.h"
#include "core/log.h"

namespace loupe {
namespace {

std::string egl_error_name(EGLint code) {
  switch (code) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    default: return "EGL error " + std::to_string(code);
  }
}

bool has_extension(const char* list, const char* name) {
  if (list == nullptr) return false;
  const std::size_t n = std::strlen(name);
  for (const char* p = std::strstr(list, name); p != nullptr; p = std::strstr(p + 1, name)) {
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  }
  return false;
}

// A hardware EGL device (one backed by a DRM node and not Mesa's software device), or nullptr.
EGLDeviceEXT find_hardware_device(std::string* why_not) {
  const char* client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!has_extension(client_ext, "EGL_EXT_device_enumeration") ||
      !has_extension(client_ext, "EGL_EXT_platform_device")) {
    *why_not = "EGL_EXT_device_enumeration / EGL_EXT_platform_device not offered";
    return nullptr;
  }
  auto query_devices =
      reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  auto query_device_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
      eglGetProcAddress("eglQueryDeviceStringEXT"));
  if (query_devices == nullptr || query_device_string == nullptr) {
    *why_not = "eglQueryDevicesEXT missing";
    return nullptr;
  }
  EGLint count = 0;
  if (!query_devices(0, nullptr, &count) || count <= 0) {
    *why_not = "no EGL devices";
    return nullptr;
  }
  std::vector<EGLDeviceEXT> devices(static_cast<std::size_t>(count));
  query_devices(count, devices.data(), &count);
  for (EGLDeviceEXT dev : devices) {
    const char* ext = query_device_string(dev, EGL_EXTENSIONS);
    if (has_extension(ext, "EGL_MESA_device_software")) continue;
    return dev;
  }
  *why_not = "only a software EGL device";
  return nullptr;
}

}  // namespace

EglPlatform egl_platform_from_string(const std::string& name) {
  if (name == "auto") return EglPlatform::kAuto;
  if (name == "device") return EglPlatform::kDevice;
  if (name == "surfaceless") return EglPlatform::kSurfaceless;
  throw Error("unknown EGL platform '" + name + "' (expected auto, device or surfaceless)");
}

std::unique_ptr<EglContext> EglContext::create(EglPlatform platform) {
  if (platform == EglPlatform::kAuto) {
    if (const char* env = std::getenv("LOUPE_EGL_PLATFORM"); env != nullptr && *env != '\0') {
      platform = egl_platform_from_string(env);
    }
  }
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_platform_display == nullptr) {
    throw Error("no OpenGL context: EGL has no eglGetPlatformDisplayEXT (is libegl1 installed?)");
  }

  EGLDisplay display = EGL_NO_DISPLAY;
  std::string platform_name;
  if (platform != EglPlatform::kSurfaceless) {
    std::string why_not;
    if (EGLDeviceEXT dev = find_hardware_device(&why_not)) {
      display = get_platform_display(EGL_PLATFORM_DEVICE_EXT, dev, nullptr);
      platform_name = "EGL device";
    } else if (platform == EglPlatform::kDevice) {
      throw Error("no OpenGL context: EGL device platform requested but " + why_not);
    } else {
      LOUPE_LOG(kDebug, "EGL device platform not used: " << why_not);
    }
  }
  if (display == EGL_NO_DISPLAY) {
    const char* client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!has_extension(client_ext, "EGL_MESA_platform_surfaceless")) {
      throw Error("no OpenGL context: EGL offers neither a GPU device nor Mesa's surfaceless platform");
    }
    display = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    platform_name = "EGL surfaceless";
  }
  if (display == EGL_NO_DISPLAY) {
    throw Error("no OpenGL context: " + platform_name + " display: " + egl_error_name(eglGetError()));
  }
  EGLint major = 0, minor = 0;
  if (!eglInitialize(display, &major, &minor)) {
    throw Error("no OpenGL context: eglInitialize (" + platform_name + "): " +
                egl_error_name(eglGetError()));
  }
  std::unique_ptr<EglContext> ctx(new EglContext());
  ctx->display_ = display;
  if (!eglBindAPI(EGL_OPENGL_API)) {
    throw Error("no OpenGL context: eglBindAPI(EGL_OPENGL_API): " + egl_error_name(eglGetError()));
  }
  // The renderer draws into its own framebuffers, so no surface is needed: a config-less context
  // where the display allows it, else any config that can render OpenGL into a pbuffer.
  EGLConfig config = EGL_NO_CONFIG_KHR;
  if (!has_extension(eglQueryString(display, EGL_EXTENSIONS), "EGL_KHR_no_config_context")) {
    const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE,
                                     EGL_PBUFFER_BIT, EGL_NONE};
    EGLint num_configs = 0;
    if (!eglChooseConfig(display, config_attribs, &config, 1, &num_configs) || num_configs < 1) {
      throw Error("no OpenGL context: no EGL config with OpenGL on " + platform_name);
    }
  }
  const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5,
                                    EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                    EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, context_attribs);
  if (context == EGL_NO_CONTEXT) {
    throw Error("no OpenGL context: OpenGL 4.5 core not available on " + platform_name + ": " +
                egl_error_name(eglGetError()));
  }
  ctx->context_ = context;
  ctx->make_current();
  ctx->description_ = platform_name + ": " + current_gl_renderer();
  LOUPE_LOG(kDebug, "OpenGL context: " << ctx->description_);
  return ctx;
}

EglContext::~EglContext() {
  if (display_ != nullptr) {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context_ != nullptr) eglDestroyContext(display_, context_);
    eglTerminate(display_);
  }
}

void EglContext::make_current() {
  if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_)) {
    throw Error("eglMakeCurrent failed: " + egl_error_name(eglGetError()));
  }
}

}  // namespace loupe
