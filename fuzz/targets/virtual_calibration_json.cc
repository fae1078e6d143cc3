// A virtual calibration document as `loupe calib virtual --init` reads it (a result is a start).
#include "calib/virtual_calibration_io.h"
#include "core/json_reader.h"
#include "fuzz/fuzz_target.h"

LOUPE_FUZZ_TARGET(virtual_calibration_json) {
  const auto file = loupe::fuzz::input_file(loupe::fuzz::as_text(data, size), "input/virtual.json");
  loupe::fuzz::read_or_refuse([&] {
    const loupe::JsonDocument document(file);
    loupe::calib::virtual_start_from_json(document.root());
  });
}
