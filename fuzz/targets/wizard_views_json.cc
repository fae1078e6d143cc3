// The views the calibration wizard kept for a camera (calibration/wizard/<camera>_views.json), as
// `loupe gui --wizard` resumes them. Only the reading: the Zhang solve on what was resumed takes
// 0.2 s (1 s under the sanitizers), and is the calibration's, not the file's.
#include "assembly/intrinsics_wizard.h"
#include "core/json_reader.h"
#include "fuzz/fuzz_target.h"

LOUPE_FUZZ_TARGET(wizard_views_json) {
  const auto file = loupe::fuzz::input_file(loupe::fuzz::as_text(data, size), "wizard/CCD-3_views.json");
  loupe::fuzz::read_or_refuse([&] {
    loupe::assembly::IntrinsicsWizard wizard("CCD-3", cv::Size(2448, 2050), {});
    wizard.restore(loupe::JsonNode::parse_file(file), file.string());
  });
}
