#include "core/image_io.h"

#include <opencv2/imgcodecs.hpp>
#include <unistd.h>

#include "core/error.h"

namespace loupe {

void write_image_atomically(const std::filesystem::path& file, const cv::Mat& image) {
  if (image.empty()) throw Error(file.string() + ": refusing to write an empty image");
  std::error_code ec;
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path(), ec);
  if (ec) throw Error(file.string() + ": cannot create folder: " + ec.message());
  // Keep the extension last: OpenCV picks the encoder from it.
  std::filesystem::path tmp = file;
  tmp.replace_filename("." + file.stem().string() + ".tmp" + std::to_string(::getpid()) +
                       file.extension().string());
  bool ok = false;
  try {
    ok = cv::imwrite(tmp.string(), image);
  } catch (const cv::Exception& e) {
    std::filesystem::remove(tmp, ec);
    throw Error(file.string() + ": cannot encode image: " + e.what());
  }
  if (!ok) {
    std::filesystem::remove(tmp, ec);
    throw Error(file.string() +
                ": cannot write image (disk full, file too large, unwritable folder or unknown extension)");
  }
  std::filesystem::rename(tmp, file, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw Error(file.string() + ": cannot rename temporary file: " + ec.message());
  }
}

}  // namespace loupe
