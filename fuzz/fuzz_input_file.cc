#include <unistd.h>

#include <fstream>
#include <stdexcept>
#include <system_error>

#include "fuzz/fuzz_target.h"

namespace loupe::fuzz {

std::map<std::string, TargetFunction>& registered_targets() {
  static std::map<std::string, TargetFunction> targets;
  return targets;
}

TargetRegistration::TargetRegistration(const char* name, TargetFunction function) {
  registered_targets()[name] = function;
}

namespace {

// Made on first use, removed when the program ends normally (a crash leaves it for a look).
struct ScratchFolder {
  std::filesystem::path root;
  ScratchFolder();
  ~ScratchFolder() {
    std::error_code ignored;
    std::filesystem::remove_all(root, ignored);
  }
};

ScratchFolder::ScratchFolder()
    : root(std::filesystem::temp_directory_path() / ("loupe-fuzz-" + std::to_string(::getpid()))) {
  std::filesystem::create_directories(root);
  const std::filesystem::path assets = LOUPE_FUZZ_ASSET_DIR;
  std::filesystem::create_directory_symlink(assets / "models", root / "models");
  // The example scenes, for bench files that name "../scenes/paper000.json".
  std::filesystem::create_directories(root / "scenes");
  for (const auto& entry : std::filesystem::directory_iterator(assets / "scenes")) {
    if (entry.path().extension() != ".json") continue;
    std::filesystem::copy_file(entry.path(), root / "scenes" / entry.path().filename(),
                               std::filesystem::copy_options::overwrite_existing);
  }
}

}  // namespace

std::filesystem::path input_file(std::string_view bytes, const std::string& relative) {
  static const ScratchFolder scratch;
  const std::filesystem::path file = scratch.root / relative;
  std::filesystem::create_directories(file.parent_path());
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw std::runtime_error("fuzz: cannot write " + file.string());
  return file;
}

}  // namespace loupe::fuzz
