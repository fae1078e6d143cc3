#include "core/build_info.h"

namespace loupe {

std::string loupe_version_line() {
  return "loupe " + std::string(loupe_version()) + " (git " + std::string(loupe_git_commit()) + ")";
}

nlohmann::json loupe_build_json() {
  return {{"version", std::string(loupe_version())}, {"git_commit", std::string(loupe_git_commit())}};
}

}  // namespace loupe
