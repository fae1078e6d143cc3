#include "hw/frame_recorder.h"

#include "core/json_reader.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "core/error.h"
#include "core/image_io.h"
#include "hw/image_sequence_camera.h"

namespace loupe::hw {
namespace fs = std::filesystem;

FrameRecorder::FrameRecorder(const fs::path& folder, const FrameRecorderOptions& options)
    : folder_(folder), options_(options) {
  const std::string& ext = options.extension;
  if (ext != ".png" && ext != ".tif" && ext != ".tiff") {
    throw Error(folder.string() + ": recorder extension \"" + ext + "\" is not lossless (.png, .tif or .tiff)");
  }
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) throw Error(folder.string() + ": cannot create the recording folder: " + ec.message());
  const fs::path index = index_file();
  // O_EXCL: never mix two recordings in one index.
  fd_ = ::open(index.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    const int err = errno;
    throw Error(index.string() + (err == EEXIST ? ": a recording is already there"
                                                : std::string(": cannot create: ") + std::strerror(err)));
  }
  append(std::string(kSequenceIndexHeader) + "\n");
}

FrameRecorder::~FrameRecorder() {
  if (fd_ >= 0) ::close(fd_);
}

fs::path FrameRecorder::index_file() const { return folder_ / kSequenceIndexFile; }

void FrameRecorder::append(const std::string& text) {
  // One write per row: with O_APPEND a row is either in the file whole or not at all (short writes
  // happen only on a full disk, and are reported).
  const ssize_t n = ::write(fd_, text.data(), text.size());
  if (n != static_cast<ssize_t>(text.size())) {
    const std::string why = n < 0 ? std::strerror(errno) : "short write (disk full?)";
    throw Error(index_file().string() + ": cannot append: " + why);
  }
}

void FrameRecorder::check_frame(const Frame& frame) const {
  if (frame.image.empty()) throw Error(folder_.string() + ": cannot record an empty frame (id " +
                                       std::to_string(frame.frame_id) + ")");
  if (have_last_id_ && frame.frame_id <= last_id_) {
    throw Error(folder_.string() + ": frame_id " + std::to_string(frame.frame_id) +
                " does not increase (previous " + std::to_string(last_id_) + ")");
  }
  if (!std::isfinite(frame.timestamp_s)) {
    throw Error(folder_.string() + ": frame " + std::to_string(frame.frame_id) + " has no finite timestamp");
  }
}

fs::path FrameRecorder::record(const Frame& frame, const nlohmann::json& truth) {
  check_frame(frame);  // before anything is written: no truth file without its frame
  char name[40];
  std::snprintf(name, sizeof name, "frame_%06zu.truth.json", count_);
  write_file_atomically(folder_ / name, truth.dump(1) + "\n");
  return record(frame);
}

fs::path FrameRecorder::record(const Frame& frame) {
  check_frame(frame);
  char name[32];
  std::snprintf(name, sizeof name, "frame_%06zu", count_);
  const std::string file = name + options_.extension;
  const fs::path path = folder_ / file;
  write_image_atomically(path, frame.image);
  // Shortest text that reads back to the same double: playback gets the identical timestamp.
  char ts[64];
  const auto [end, ec] = std::to_chars(ts, ts + sizeof ts, frame.timestamp_s);
  if (ec != std::errc()) throw Error(folder_.string() + ": cannot format timestamp");
  append(std::to_string(frame.frame_id) + "," + std::string(ts, end) + "," + file + "\n");
  have_last_id_ = true;
  last_id_ = frame.frame_id;
  ++count_;
  return path;
}

}  // namespace loupe::hw
