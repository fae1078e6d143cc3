// Where the binary finds its data (benches, scenes, models), in the order issue 18 gives:
// $LOUPE_ASSET_DIR, the install prefix's share/loupe (found next to the binary first, so an
// installed tree moved or unpacked elsewhere, as `dpkg -x` does, still finds its own), then the
// source folder of the build tree the binary was built in.
#include <cstdlib>
#include <string>
#include <system_error>
#include <unistd.h>
#include <vector>

#include "app/commands.h"
#include "core/error.h"

namespace loupe::app {
namespace {

namespace fs = std::filesystem;

// A folder holding loupe's data: it has the benches the defaults name.
bool holds_assets(const fs::path& dir) {
  std::error_code ec;
  return fs::is_directory(dir / "benches", ec);
}

fs::path this_executable() {
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe;
}

}  // namespace

std::vector<fs::path> asset_dir_candidates() {
  std::vector<fs::path> out;
  if (const fs::path exe = this_executable(); !exe.empty()) {
    out.push_back((exe.parent_path().parent_path() / LOUPE_INSTALL_DATA_SUBDIR).lexically_normal());
  }
  out.push_back(fs::path(LOUPE_INSTALL_PREFIX) / LOUPE_INSTALL_DATA_SUBDIR);
  out.push_back(LOUPE_BUILT_ASSET_DIR);
  return out;
}

fs::path default_asset_dir() {
  if (const char* env = std::getenv("LOUPE_ASSET_DIR"); env != nullptr && *env != '\0') {
    if (!holds_assets(env)) {
      throw Error(std::string("LOUPE_ASSET_DIR=") + env + " holds no loupe data (no benches/ folder in it)");
    }
    return env;
  }
  std::string looked;
  for (const fs::path& dir : asset_dir_candidates()) {
    if (holds_assets(dir)) return dir;
    looked += (looked.empty() ? "" : ", ") + dir.string();
  }
  throw Error("cannot find loupe's data (benches, scenes, models); looked in " + looked +
              "; reinstall loupe, set LOUPE_ASSET_DIR to a folder holding them, or give every file on the command line");
}

}  // namespace loupe::app
