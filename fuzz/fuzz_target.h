#pragma once
// One fuzz target: bytes a user could hand loupe, fed to the code that reads them. It must not
// crash, hang, leak or throw anything but loupe::Error: a bad input is refused with a message that
// names it, as every loader promises. The same source builds two ways (fuzz/CMakeLists.txt):
// - with clang and libFuzzer (scripts/fuzz.sh), where LOUPE_FUZZ_TARGET defines
//   LLVMFuzzerTestOneInput and each target is its own program;
// - with any compiler into loupe_fuzz_replay, which runs the targets over kept inputs (the seed
//   corpora and every crash found, under tests/fuzz/), so that the normal ctest run replays them.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>

#include "core/error.h"

namespace loupe::fuzz {

using TargetFunction = void (*)(const std::uint8_t* data, std::size_t size);

// Every target linked into this program, by name (the replay program's table).
std::map<std::string, TargetFunction>& registered_targets();
struct TargetRegistration {
  TargetRegistration(const char* name, TargetFunction function);
};

// How many reads of this input were refused so far (the replay resets it per input and reports
// how many of its inputs were read whole: a seed that is refused starts the fuzzer off shallow).
inline int& refusals() {
  static int count = 0;
  return count;
}

inline std::string& last_refusal() {
  static std::string message;
  return message;
}

// Runs `read`; loupe::Error is the refusal a bad input deserves, anything else escapes.
template <class Read>
void read_or_refuse(Read&& read) {
  try {
    read();
  } catch (const loupe::Error& e) {
    ++refusals();
    last_refusal() = e.what();
  }
}

// The input as text.
inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// Writes `bytes` to `relative` (e.g. "scenes/input.json") under this process's scratch folder and
// returns its path. The folder holds models/ (links to assets/models) and scenes/ (copies of
// assets/scenes), so that "../models/component_a.glb" and "../scenes/paper000.json", as the example
// files name them, are found and the reader gets past them to the rest of the file.
std::filesystem::path input_file(std::string_view bytes, const std::string& relative);

}  // namespace loupe::fuzz

#ifdef LOUPE_LIBFUZZER
#define LOUPE_FUZZ_TARGET(name)                                                            \
  static void loupe_fuzz_##name(const std::uint8_t* data, std::size_t size);              \
  extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {     \
    loupe_fuzz_##name(data, size);                                                         \
    return 0;                                                                              \
  }                                                                                        \
  static void loupe_fuzz_##name(const std::uint8_t* data, std::size_t size)
#else
#define LOUPE_FUZZ_TARGET(name)                                                            \
  static void loupe_fuzz_##name(const std::uint8_t* data, std::size_t size);              \
  static const ::loupe::fuzz::TargetRegistration loupe_fuzz_registration_##name(#name,    \
                                                                               loupe_fuzz_##name); \
  static void loupe_fuzz_##name(const std::uint8_t* data, std::size_t size)
#endif
