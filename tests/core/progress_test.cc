#include "core/progress.h"

#include <gtest/gtest.h>

namespace loupe {
namespace {

TEST(ProgressBar, WritesAtTenPercentStepsWhenNotATerminal) {
  testing::internal::CaptureStderr();
  {
    ProgressBar bar("trials", 40);
    for (int i = 0; i < 40; ++i) bar.advance();
    EXPECT_EQ(bar.done(), 40);
  }
  const std::string out = testing::internal::GetCapturedStderr();
  int lines = 0;
  for (char c : out) lines += c == '\n';
  EXPECT_EQ(lines, 11);  // 0 %, 10 %, ..., 100 %
  EXPECT_NE(out.find("trials  [##############################]  40/40"), std::string::npos);
}

TEST(ProgressBar, ClampsAndIsSilentForNothing) {
  testing::internal::CaptureStderr();
  {
    ProgressBar none("nothing", 0);
    none.advance(5);
    ProgressBar bar("x", 2);
    bar.advance(5);
    EXPECT_EQ(bar.done(), 2);
  }
  const std::string out = testing::internal::GetCapturedStderr();
  EXPECT_EQ(out.find("nothing"), std::string::npos);
  EXPECT_NE(out.find("2/2"), std::string::npos);
}

}  // namespace
}  // namespace loupe
