#pragma once
// Records frames from any CameraDevice in the image-sequence format (see image_sequence_camera.h),
// crash-safe: each image is written atomically before its row, and each row goes to frames.csv in
// one append write, so a crash leaves at most an image without a row, never a row without its
// image or half a row.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "hw/frame.h"

namespace loupe::hw {

struct FrameRecorderOptions {
  // Lossless formats only: ".png" (8/16-bit grey, 8-bit BGR) or ".tif"/".tiff".
  std::string extension = ".png";
};

class FrameRecorder {
 public:
  // Creates the folder if needed and frames.csv with its header. Throws loupe::Error naming the
  // folder or file when it cannot, or when the folder already holds a recording (frames.csv).
  explicit FrameRecorder(const std::filesystem::path& folder, const FrameRecorderOptions& options = {});
  ~FrameRecorder();
  FrameRecorder(const FrameRecorder&) = delete;
  FrameRecorder& operator=(const FrameRecorder&) = delete;

  // Writes frame_NNNNNN<ext> (counting from 0) and its row; returns the image's path. Throws
  // loupe::Error for an empty image, a frame_id that does not increase, a non-finite timestamp or a
  // failed write.
  std::filesystem::path record(const Frame& frame);
  // The same, with the simulated bench's truth written beside the image as
  // frame_NNNNNN.truth.json (atomically, before the frame's row).
  std::filesystem::path record(const Frame& frame, const nlohmann::json& truth);

  std::size_t frames_recorded() const { return count_; }
  const std::filesystem::path& folder() const { return folder_; }
  std::filesystem::path index_file() const;

 private:
  void append(const std::string& text);
  void check_frame(const Frame& frame) const;

  std::filesystem::path folder_;
  FrameRecorderOptions options_;
  int fd_ = -1;
  std::size_t count_ = 0;
  bool have_last_id_ = false;
  std::uint64_t last_id_ = 0;
};

}  // namespace loupe::hw
