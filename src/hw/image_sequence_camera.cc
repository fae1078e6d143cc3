#include "hw/image_sequence_camera.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"

namespace loupe::hw {
namespace fs = std::filesystem;
namespace {

constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();

template <typename T>
bool parse_whole(const std::string& text, T& value) {
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  return ec == std::errc() && ptr == end && !text.empty();
}

}  // namespace

std::vector<SequenceEntry> read_sequence_index(const fs::path& folder) {
  if (!fs::is_directory(folder)) throw Error(folder.string() + ": no such image-sequence folder");
  const fs::path index = folder / kSequenceIndexFile;
  std::ifstream in(index);
  if (!in) throw Error(index.string() + ": cannot open the sequence index");
  std::vector<SequenceEntry> entries;
  std::string line;
  int line_no = 0;
  auto fail = [&](const std::string& why) -> Error {
    return Error(index.string() + ":" + std::to_string(line_no) + ": " + why);
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line_no == 1) {
      if (line != kSequenceIndexHeader) {
        throw fail("expected the header \"" + std::string(kSequenceIndexHeader) + "\", found \"" + line + "\"");
      }
      continue;
    }
    const auto c1 = line.find(',');
    const auto c2 = c1 == std::string::npos ? c1 : line.find(',', c1 + 1);
    if (c2 == std::string::npos || line.find(',', c2 + 1) != std::string::npos) {
      throw fail("expected 3 fields frame_id,timestamp_s,file, found \"" + line + "\"");
    }
    SequenceEntry e;
    const std::string id_text = line.substr(0, c1);
    const std::string ts_text = line.substr(c1 + 1, c2 - c1 - 1);
    const std::string file_text = line.substr(c2 + 1);
    if (!parse_whole(id_text, e.frame_id)) throw fail("frame_id \"" + id_text + "\" is not an unsigned integer");
    if (!parse_whole(ts_text, e.timestamp_s) || !std::isfinite(e.timestamp_s)) {
      throw fail("timestamp_s \"" + ts_text + "\" is not a finite number");
    }
    if (file_text.empty()) throw fail("empty file name");
    if (!entries.empty()) {
      if (e.frame_id <= entries.back().frame_id) {
        throw fail("frame_id " + id_text + " does not increase (previous " +
                   std::to_string(entries.back().frame_id) + ")");
      }
      if (e.timestamp_s < entries.back().timestamp_s) throw fail("timestamp_s " + ts_text + " goes backwards");
    }
    e.file = folder / file_text;
    if (!fs::is_regular_file(e.file)) throw fail("image " + e.file.string() + " does not exist");
    entries.push_back(std::move(e));
  }
  if (line_no == 0) throw Error(index.string() + ": empty file (no header)");
  if (entries.empty()) throw Error(index.string() + ": no frames");
  return entries;
}

ImageSequenceCamera::ImageSequenceCamera(const fs::path& folder)
    : folder_(folder), entries_(read_sequence_index(folder)) {
  const cv::Mat first = read(entries_.front());
  type_ = first.type();
  size_ = first.size();
  roi_ = cv::Rect({0, 0}, size_);
  switch (type_) {
    case CV_8UC1: format_ = PixelFormat::kMono8; break;
    case CV_16UC1: format_ = PixelFormat::kMono16; break;
    case CV_8UC3: format_ = PixelFormat::kBgr8; break;
    default:
      throw Error(entries_.front().file.string() + ": OpenCV type " + std::to_string(type_) +
                  " is not a camera format (8-bit grey or BGR, 16-bit grey)");
  }
}

std::string ImageSequenceCamera::name() const { return "image sequence '" + folder_.string() + "'"; }

cv::Mat ImageSequenceCamera::read(const SequenceEntry& entry) const {
  cv::Mat image;
  try {
    image = cv::imread(entry.file.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw Error(entry.file.string() + ": cannot decode image: " + e.what());
  }
  if (image.empty()) throw Error(entry.file.string() + ": cannot read image");
  return image;
}

Frame ImageSequenceCamera::grab() {
  if (next_ >= entries_.size()) {
    throw Error(name() + ": end of the sequence after " + std::to_string(entries_.size()) + " frames");
  }
  const SequenceEntry& entry = entries_[next_];
  cv::Mat image = read(entry);
  if (image.type() != type_ || image.size() != size_) {
    throw Error(entry.file.string() + ": " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                " of OpenCV type " + std::to_string(image.type()) + " differs from the first frame (" +
                std::to_string(size_.width) + "x" + std::to_string(size_.height) + ", type " +
                std::to_string(type_) + ")");
  }
  ++next_;
  Frame frame;
  frame.frame_id = entry.frame_id;
  frame.timestamp_s = entry.timestamp_s;
  frame.image = roi_.size() == size_ ? image : image(roi_).clone();
  return frame;
}

void ImageSequenceCamera::set_exposure_us(double) {
  throw Error(name() + ": a recorded sequence cannot change its exposure");
}
double ImageSequenceCamera::exposure_us() const { return kUnknown; }
void ImageSequenceCamera::set_gain_db(double) { throw Error(name() + ": a recorded sequence cannot change its gain"); }
double ImageSequenceCamera::gain_db() const { return kUnknown; }

void ImageSequenceCamera::set_roi(const cv::Rect& roi) {
  const cv::Rect full({0, 0}, size_);
  const cv::Rect r = roi.empty() ? full : roi;
  if ((r & full) != r) {
    throw Error(name() + ": ROI " + std::to_string(r.x) + "," + std::to_string(r.y) + "," + std::to_string(r.width) +
                "," + std::to_string(r.height) + " is outside the " + std::to_string(size_.width) + "x" +
                std::to_string(size_.height) + " frames");
  }
  roi_ = r;
}

void ImageSequenceCamera::set_frame_rate_hz(double) {
  throw Error(name() + ": a recorded sequence cannot change its frame rate");
}

double ImageSequenceCamera::frame_rate_hz() const {
  if (entries_.size() < 2) return kUnknown;
  const double span = entries_.back().timestamp_s - entries_.front().timestamp_s;
  return span > 0.0 ? static_cast<double>(entries_.size() - 1) / span : kUnknown;
}

}  // namespace loupe::hw
