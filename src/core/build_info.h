#pragma once
// Which build of loupe this is: its version (the CMake project's) and the git commit its sources
// came from, written at build time by cmake/build_info.cmake. `loupe --version` prints them and
// every session and report records them, so a result can be traced to the code that made it.
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace loupe {

// "0.1.0".
std::string_view loupe_version();
// The short commit ("3f2a9c1b7d40"), "-dirty" appended when tracked files differed from it at
// build time, or "unknown" when the sources were not a git checkout.
std::string_view loupe_git_commit();
// "loupe 0.1.0 (git 3f2a9c1b7d40)".
std::string loupe_version_line();
// {"version": ..., "git_commit": ...}: what sessions and reports record.
nlohmann::json loupe_build_json();

}  // namespace loupe
