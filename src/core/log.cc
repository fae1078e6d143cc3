#include "core/log.h"

#include "core/log_observer.h"
#include "core/printable_text.h"

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <mutex>

namespace loupe {
namespace {

LogLevel level_from_env() {
  const char* env = std::getenv("LOUPE_LOG_LEVEL");
  if (env == nullptr) return LogLevel::kInfo;
  if (std::strcmp(env, "debug") == 0) return LogLevel::kDebug;
  if (std::strcmp(env, "warn") == 0) return LogLevel::kWarn;
  if (std::strcmp(env, "error") == 0) return LogLevel::kError;
  return LogLevel::kInfo;
}

std::atomic<LogLevel>& current_level() {
  static std::atomic<LogLevel> level{level_from_env()};
  return level;
}

std::mutex& log_mutex() {
  static std::mutex mutex;
  return mutex;
}

LogObserver& observer() {
  static LogObserver o;
  return o;
}

}  // namespace

const char* to_string(LogLevel level) {
  switch (level) {
    case LogLevel::kDebug: return "debug";
    case LogLevel::kInfo: return "info";
    case LogLevel::kWarn: return "warn";
    case LogLevel::kError: return "error";
  }
  return "?";
}

void set_log_observer(LogObserver o) {
  std::lock_guard<std::mutex> lock(log_mutex());
  observer() = std::move(o);
}

void set_log_level(LogLevel level) { current_level() = level; }
LogLevel log_level() { return current_level(); }

void log_message(LogLevel level, const std::string& raw_message) {
  const std::string message = printable_text(raw_message);  // it may quote a file or a device
  std::lock_guard<std::mutex> lock(log_mutex());
  std::cerr << "[loupe " << to_string(level) << "] " << message << '\n';
  if (observer()) observer()(level, message);
}

}  // namespace loupe
