#include "core/error.h"

#include "core/printable_text.h"

namespace loupe {

Error::Error(const std::string& message) : std::runtime_error(printable_text(message)) {}

Error with_context(const std::string& context, const std::exception& inner) {
  return Error(context + ": " + inner.what());
}

void check_failed(const char* condition, const char* file, int line, const std::string& message) {
  throw Error(std::string("internal check failed (") + condition + ") at " + file + ":" +
              std::to_string(line) + ": " + message);
}

}  // namespace loupe
