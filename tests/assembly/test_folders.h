#pragma once
// Scratch folders for the assembly tests: one root per test process (ctest runs each test in its
// own), removed at exit unless LOUPE_KEEP_TEST_OUTPUT is set; and the repository they read.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace loupe::assembly::testing {

inline std::filesystem::path test_root() {
  return std::filesystem::temp_directory_path() / ("loupe_assembly_test_" + std::to_string(::getpid()));
}

struct RemoveTestRoot {
  ~RemoveTestRoot() {
    std::error_code ec;
    if (!std::getenv("LOUPE_KEEP_TEST_OUTPUT")) std::filesystem::remove_all(test_root(), ec);
  }
};
inline RemoveTestRoot remove_test_root;

// test_root()/name, emptied.
inline std::filesystem::path fresh_dir(const std::string& name) {
  const std::filesystem::path dir = test_root() / name;
  std::filesystem::remove_all(dir);
  return dir;
}

// The repository (its assets/), from ctest's LOUPE_SOURCE_DIR; empty when that is not set.
inline std::filesystem::path source_dir() {
  const char* s = std::getenv("LOUPE_SOURCE_DIR");
  return s ? std::filesystem::path(s) : std::filesystem::path();
}

inline std::string read_all(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace loupe::assembly::testing
