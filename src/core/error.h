#pragma once
// One error mechanism for all of loupe: exceptions that carry where the problem is.
// Bad input (files, parameters, device replies) throws loupe::Error with a message that names the
// file, key or device; programmer mistakes are checked with LOUPE_CHECK.
#include <stdexcept>
#include <string>

namespace loupe {

// The message is kept printable (core/printable_text.h): it may quote a file's bytes.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message);
};

// Returns a new Error whose message is "context: original message".
Error with_context(const std::string& context, const std::exception& inner);

[[noreturn]] void check_failed(const char* condition, const char* file, int line,
                               const std::string& message);

}  // namespace loupe

#define LOUPE_CHECK(cond, msg)                                        \
  do {                                                                \
    if (!(cond)) ::loupe::check_failed(#cond, __FILE__, __LINE__, msg); \
  } while (0)
