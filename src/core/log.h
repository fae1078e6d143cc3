#pragma once
// A small levelled logger writing to stderr. The level comes from LOUPE_LOG_LEVEL
// (debug, info, warn, error; default info) or set_log_level().
#include <sstream>
#include <string>

namespace loupe {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3 };

void set_log_level(LogLevel level);
LogLevel log_level();
void log_message(LogLevel level, const std::string& message);

}  // namespace loupe

#define LOUPE_LOG(level, expr)                                                     \
  do {                                                                             \
    if (::loupe::LogLevel::level >= ::loupe::log_level()) {                       \
      std::ostringstream loupe_log_stream_;                                        \
      loupe_log_stream_ << expr;                                                   \
      ::loupe::log_message(::loupe::LogLevel::level, loupe_log_stream_.str());     \
    }                                                                              \
  } while (0)
