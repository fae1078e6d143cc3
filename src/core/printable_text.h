#pragma once
// Text that is safe to show: messages that quote a user's file (a parser's "last read: '...'", a
// key or value it names) reach a terminal, the window and the session log. Valid UTF-8 is kept as
// it is; every byte that is not part of a valid UTF-8 sequence (stray continuation bytes,
// truncated, overlong or surrogate sequences, code points past U+10FFFF) and every control
// character but newline and tab is written as \xHH, so a mutated file can neither garble a
// terminal (escape sequences) nor make a JSON log refuse the message.
#include <string>
#include <string_view>

namespace loupe {

std::string printable_text(std::string_view text);

}  // namespace loupe
