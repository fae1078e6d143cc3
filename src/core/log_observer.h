#pragma once
// A second destination for the logger's messages (core/log.h), besides stderr: the workstation's
// log pane. The observer is called for every message at or above the log level, from whichever
// thread logged it, with the logger's lock held: it must be quick and must not log.
#include <functional>
#include <string>

#include "core/log.h"

namespace loupe {

using LogObserver = std::function<void(LogLevel level, const std::string& message)>;

// Replaces the observer (an empty function removes it).
void set_log_observer(LogObserver observer);

const char* to_string(LogLevel level);

}  // namespace loupe
