#pragma once
// Image files written atomically (temp file + rename), so a crash never leaves half an image.
#include <filesystem>
#include <opencv2/core.hpp>

namespace loupe {

// The format follows the extension (.png, .tiff, ...). Creates missing parent folders. Throws
// loupe::Error naming the file when OpenCV cannot encode the image or the file cannot be written.
void write_image_atomically(const std::filesystem::path& file, const cv::Mat& image);

}  // namespace loupe
