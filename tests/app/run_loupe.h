#pragma once
// Runs the built `loupe` binary (its path compiled in as LOUPE_EXE) as a user would, capturing
// what it prints and its exit code.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace loupe::testing {

struct CommandResult {
  int exit_code;
  std::string output;  // stdout and stderr
};

// `env_prefix` goes before the binary (e.g. "env -u DISPLAY").
inline CommandResult run_loupe(const std::string& args, const std::string& env_prefix = "") {
  const std::string cmd = env_prefix + " '" + std::string(LOUPE_EXE) + "' " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  while (pipe != nullptr && std::fgets(buf.data(), buf.size(), pipe) != nullptr) out += buf.data();
  const int status = pipe != nullptr ? pclose(pipe) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace loupe::testing
