#pragma once
// For tests of threaded code (the workstation's worker): waits, polling, until a condition holds.
#include <chrono>
#include <thread>

namespace loupe::testing {

// Polls `done` every 5 ms for up to timeout_s; returns whether it held.
template <typename F>
bool eventually(F done, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return done();
}

}  // namespace loupe::testing
