#pragma once
// A recorded camera: a folder of image files with their frame ids and timestamps, played back as a
// CameraDevice (FrameRecorder writes the format from any camera).
//
// The format. A folder holding `frames.csv` and the image files it names:
//
//   frame_id,timestamp_s,file
//   0,1797215524.473136,frame_000000.png
//   1,1797215524.493105,frame_000001.png
//
// - The first line is exactly the header above.
// - frame_id: unsigned decimal integer, strictly increasing down the file (gaps are dropped frames).
// - timestamp_s: the frame's timestamp in seconds (decimal, as std::to_chars writes a double: the
//   shortest text that reads back to the same double), never decreasing.
// - file: the image's path relative to the folder, without commas; any file cv::imread reads
//   unchanged (PNG 8/16-bit grey or 8-bit BGR, TIFF). Every frame has the size and type of the first.
// - No quoting, no blank lines between rows; a final newline is optional; "\r\n" is accepted.
#include <filesystem>
#include <string>
#include <vector>

#include "hw/camera_device.h"

namespace loupe::hw {

// The index file's name and header line (without the newline).
inline constexpr const char* kSequenceIndexFile = "frames.csv";
inline constexpr const char* kSequenceIndexHeader = "frame_id,timestamp_s,file";

struct SequenceEntry {
  std::uint64_t frame_id = 0;
  double timestamp_s = 0.0;
  std::filesystem::path file;  // absolute (folder / the row's file)
};

// Reads and checks <folder>/frames.csv and that every file it names exists. Throws loupe::Error
// naming the folder, or frames.csv and its line, for what is wrong.
std::vector<SequenceEntry> read_sequence_index(const std::filesystem::path& folder);

class ImageSequenceCamera : public CameraDevice {
 public:
  // Reads the index and the first image (for format and size). Throws loupe::Error as
  // read_sequence_index does, or naming the first image when it cannot be read.
  explicit ImageSequenceCamera(const std::filesystem::path& folder);

  std::string name() const override;
  // The next frame with its recorded id and timestamp, at once (no pacing to the timestamps).
  // Throws at the end of the sequence and for an image that cannot be read or differs in size or
  // type from the first.
  Frame grab() override;

  PixelFormat pixel_format() const override { return format_; }
  cv::Size sensor_size() const override { return size_; }

  // A recording cannot be re-exposed: the setters throw, the getters return NaN (not recorded).
  void set_exposure_us(double exposure_us) override;
  double exposure_us() const override;
  void set_gain_db(double gain_db) override;
  double gain_db() const override;
  // Cut from each frame in software; must lie inside sensor_size().
  void set_roi(const cv::Rect& roi) override;
  cv::Rect roi() const override { return roi_; }
  // set throws; the rate is the recording's mean ((n - 1) / time span; NaN for fewer than 2 frames).
  void set_frame_rate_hz(double hz) override;
  double frame_rate_hz() const override;

  std::size_t size() const { return entries_.size(); }
  std::size_t position() const { return next_; }
  void rewind() { next_ = 0; }

 private:
  cv::Mat read(const SequenceEntry& entry) const;

  std::filesystem::path folder_;
  std::vector<SequenceEntry> entries_;
  std::size_t next_ = 0;
  PixelFormat format_ = PixelFormat::kMono8;
  int type_ = 0;
  cv::Size size_;
  cv::Rect roi_;
};

}  // namespace loupe::hw
