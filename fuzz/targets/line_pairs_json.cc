// A line-pairs file (`loupe calib virtual --pairs`).
#include "calib/line_pairs.h"
#include "fuzz/fuzz_target.h"

LOUPE_FUZZ_TARGET(line_pairs_json) {
  const auto file = loupe::fuzz::input_file(loupe::fuzz::as_text(data, size), "input/pairs.json");
  loupe::fuzz::read_or_refuse([&] { loupe::calib::load_line_pairs(file); });
}
