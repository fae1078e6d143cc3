// Linked into every test program of the ThreadSanitizer build (LOUPE_TSAN) only: OpenCV's
// parallel loops run on the calling thread. Its thread pool (TBB's workers) synchronises in code
// TSan does not see, so the work it hands back would be reported as racing with its caller.
#include <opencv2/core/utility.hpp>

namespace {
const bool kSerialOpenCv = (cv::setNumThreads(0), true);
}  // namespace
