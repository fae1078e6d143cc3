// loupe_fuzz_replay: runs fuzz targets over kept inputs without libFuzzer, so that every build
// (g++ included) replays the seed corpora and the crashes once found (ctest's FuzzReplay.*).
//   loupe_fuzz_replay --list
//   loupe_fuzz_replay [-v] [--slow-ms N] TARGET PATH...   (PATH: a file, or a folder, recursively)
// -v says for each input whether it was read whole or refused.
// Fails when an input escapes with anything but loupe::Error, or takes longer than N ms (a hang;
// 5000 by default, generous for a loaded CI machine: libFuzzer's own limit is 1 s).
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz/fuzz_target.h"

namespace {

std::vector<std::filesystem::path> inputs_under(const std::filesystem::path& path) {
  std::vector<std::filesystem::path> files;
  if (std::filesystem::is_directory(path)) {
    for (const auto& entry : std::filesystem::recursive_directory_iterator(path)) {
      if (entry.is_regular_file()) files.push_back(entry.path());
    }
    std::sort(files.begin(), files.end());
  } else if (std::filesystem::is_regular_file(path)) {
    files.push_back(path);
  } else {
    throw std::runtime_error(path.string() + ": no such file or folder");
  }
  return files;
}

std::vector<std::uint8_t> read_bytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot read");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The input being read, for the alarm's last word when one never returns.
char current_input[4096];

void on_alarm(int) {
  const char prefix[] = "loupe_fuzz_replay: hung on ";
  (void)!::write(2, prefix, sizeof prefix - 1);
  (void)!::write(2, current_input, std::strlen(current_input));
  (void)!::write(2, "\n", 1);
  ::_exit(1);
}

int usage() {
  std::fprintf(stderr, "usage: loupe_fuzz_replay --list | [-v] [--slow-ms N] TARGET PATH...\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  const auto& targets = loupe::fuzz::registered_targets();
  ::signal(SIGALRM, on_alarm);
  if (args.size() == 1 && args[0] == "--list") {
    for (const auto& [name, function] : targets) std::printf("%s\n", name.c_str());
    return 0;
  }
  double slow_ms = 5000;
  bool verbose = false;
  while (!args.empty() && (args[0] == "--slow-ms" || args[0] == "-v")) {
    if (args[0] == "-v") {
      verbose = true;
      args.erase(args.begin());
    } else if (args.size() >= 2) {
      slow_ms = std::stod(args[1]);
      args.erase(args.begin(), args.begin() + 2);
    } else {
      return usage();
    }
  }
  if (args.size() < 2) return usage();
  const auto target = targets.find(args[0]);
  if (target == targets.end()) {
    std::fprintf(stderr, "loupe_fuzz_replay: no target '%s' (--list names them)\n", args[0].c_str());
    return 2;
  }
  int inputs = 0, failures = 0, read_whole = 0;
  double slowest_ms = 0;
  std::string slowest;
  for (std::size_t i = 1; i < args.size(); ++i) {
    for (const auto& file : inputs_under(args[i])) {
      const std::vector<std::uint8_t> bytes = read_bytes(file);
      std::snprintf(current_input, sizeof current_input, "%s", file.c_str());
      // A hang never returns to be timed: the alarm ends it at twice the limit.
      ::alarm(static_cast<unsigned>(std::ceil(2 * slow_ms / 1000)));
      const auto start = std::chrono::steady_clock::now();
      loupe::fuzz::refusals() = 0;
      try {
        target->second(bytes.data(), bytes.size());
        if (loupe::fuzz::refusals() == 0) ++read_whole;
        if (verbose) {
          std::printf("  %s: %s\n", file.c_str(),
                      loupe::fuzz::refusals() == 0 ? "read" : ("refused: " + loupe::fuzz::last_refusal()).c_str());
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s: escaped with %s\n", target->first.c_str(), file.c_str(), e.what());
        ++failures;
      }
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      ::alarm(0);
      if (ms > slow_ms) {
        std::fprintf(stderr, "%s: %s: took %.0f ms (limit %.0f)\n", target->first.c_str(), file.c_str(), ms, slow_ms);
        ++failures;
      }
      if (ms > slowest_ms) slowest_ms = ms, slowest = file.string();
      ++inputs;
    }
  }
  std::printf("%s: %d inputs (%d read whole, %d refused), %d failed; slowest %.1f ms (%s)\n",
              target->first.c_str(), inputs, read_whole, inputs - read_whole, failures, slowest_ms,
              slowest.c_str());
  if (inputs == 0) {
    std::fprintf(stderr, "%s: no inputs under the paths given\n", target->first.c_str());
    return 1;
  }
  return failures == 0 ? 0 : 1;
}
