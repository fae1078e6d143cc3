#pragma once
// One line from several frames of the same view: the per-frame fits of an edge scatter (the
// sensor noise moves a sub-pixel edge by a few tenths of a pixel and, where an edge is made of two
// pieces, moves which piece the fit follows), and a control step that moves on one frame's lines
// chases that scatter. Per line name, the median angle and the median offset across the frames
// (the offset taken along the line's normal at the first frame's segment middle) give a line that
// a single bad frame cannot pull.
#include <map>
#include <string>
#include <vector>

#include "tracking/line_extractor.h"

namespace loupe::assembly {

// Lines found in at least half of the frames (rounded up) are kept; the others are dropped (so
// the caller's "missing features" checks see them missing). Confidence and residual are the
// medians too; the segment is the first frame's, moved onto the median line. One frame: returned
// as it is. Throws loupe::Error for no frames.
std::map<std::string, tracking::ExtractedLine> median_of_lines(
    const std::vector<std::map<std::string, tracking::ExtractedLine>>& frames);

}  // namespace loupe::assembly
