// Messages that quote a file's bytes stay printable: valid UTF-8 kept, the rest as \xHH.
#include "core/printable_text.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace loupe {
namespace {

TEST(PrintableText, KeepsAsciiValidUtf8NewlinesAndTabs) {
  EXPECT_EQ(printable_text("lateral 9.3 \xC2\xB5m, 25 \xC2\xB0\n\tok \xE2\x82\xAC \xF0\x9F\x94\xAC"),
            "lateral 9.3 \xC2\xB5m, 25 \xC2\xB0\n\tok \xE2\x82\xAC \xF0\x9F\x94\xAC");
}

TEST(PrintableText, EscapesControlCharactersAndDelete) {
  EXPECT_EQ(printable_text(std::string("a\x1b[2Jb\rc\x7f\x01", 10)), "a\\x1B[2Jb\\x0Dc\\x7F\\x01");
  EXPECT_EQ(printable_text(std::string("nul\0end", 7)), "nul\\x00end");
}

TEST(PrintableText, EscapesEveryByteOfAnInvalidSequence) {
  EXPECT_EQ(printable_text("\xff\xfe"), "\\xFF\\xFE");              // never valid
  EXPECT_EQ(printable_text("x\x80y"), "x\\x80y");                   // stray continuation byte
  EXPECT_EQ(printable_text("\xC2"), "\\xC2");                       // truncated at the end
  EXPECT_EQ(printable_text("\xE2\x82z"), "\\xE2\\x82z");            // truncated in the middle
  EXPECT_EQ(printable_text("\xC0\x80"), "\\xC0\\x80");              // overlong NUL
  EXPECT_EQ(printable_text("\xE0\x80\xAF"), "\\xE0\\x80\\xAF");     // overlong '/'
  EXPECT_EQ(printable_text("\xED\xA0\x80"), "\\xED\\xA0\\x80");     // a surrogate
  EXPECT_EQ(printable_text("\xF4\x90\x80\x80"), "\\xF4\\x90\\x80\\x80");  // past U+10FFFF
}

TEST(PrintableText, ErrorsAndTheirContextAreKeptPrintable) {
  const Error e("scene.json: last read: '\xff\x1b'");
  EXPECT_STREQ(e.what(), "scene.json: last read: '\\xFF\\x1B'");
  EXPECT_STREQ(with_context("loading", std::runtime_error("\xfe")).what(), "loading: \\xFE");
}

}  // namespace
}  // namespace loupe
