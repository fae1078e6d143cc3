// A bench file (`loupe run --bench`), with the example scenes beside it as "../scenes/*.json".
#include "fuzz/fuzz_target.h"
#include "hw/bench_config.h"

LOUPE_FUZZ_TARGET(bench_json) {
  const auto file = loupe::fuzz::input_file(loupe::fuzz::as_text(data, size), "benches/input.json");
  loupe::fuzz::read_or_refuse([&] { loupe::hw::load_bench_config(file); });
}
