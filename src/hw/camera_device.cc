#include "hw/camera_device.h"

namespace loupe::hw {

const char* to_string(PixelFormat format) {
  switch (format) {
    case PixelFormat::kMono8: return "Mono8";
    case PixelFormat::kMono16: return "Mono16";
    case PixelFormat::kBgr8: return "BGR8";
  }
  return "?";
}

}  // namespace loupe::hw
