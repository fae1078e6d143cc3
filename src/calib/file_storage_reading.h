#pragma once
// Reading calibration files through OpenCV's FileStorage safely. Its YAML parser throws for some
// malformed files (a cv::Exception from an assertion, a std::length_error it rethrows) and its
// matrix reader allocates rows x cols before it looks at the data: loupe refuses such a file with
// a loupe::Error naming it instead of escaping, or asking for gigabytes.
#include <exception>
#include <opencv2/core/persistence.hpp>
#include <string>

namespace loupe::calib {

// Short: a cv::Exception's failed condition and function ("isMap() in operator[]") rather than
// its what() (OpenCV's version, source path and line); what() for anything else.
std::string file_storage_error_reason(const std::exception& e);

// Checks YAML text before OpenCV's parser sees it, for the one document of keys that loupe's
// files are (as FileStorage writes them: "%YAML:1.0", "---", then "key: value" lines). OpenCV
// 4.6's parser goes on looking for a next document after the first, and a '-' there that does not
// begin "---" is never consumed: it spins for ever (fuzzing found "%YAML:1.0\n---L:2\n:en-\n:").
// So a second document marker, a "---" with content on its line, an end marker ("..."), a top
// level that does not begin with a key at column 0 (the first document then ends early) and
// control characters are refused. Throws std::runtime_error with the line; callers add the file.
void check_single_yaml_document(const std::string& text);

// Reads an !!opencv-matrix node (rows, cols, dt, data) once rows and cols are positive integers
// whose product is the number of values data holds (a 2^31-row claim over three numbers is
// refused before OpenCV allocates for it). Throws std::runtime_error with the reason; callers
// add the file and the key.
cv::Mat read_opencv_matrix(const cv::FileNode& node);

}  // namespace loupe::calib
