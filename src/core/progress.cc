#include "core/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <sstream>

namespace loupe {

ProgressBar::ProgressBar(std::string label, int total)
    : label_(std::move(label)),
      total_(std::max(total, 0)),
      terminal_(isatty(fileno(stderr)) != 0),
      start_(std::chrono::steady_clock::now()) {
  if (total_ > 0) draw("");
}

ProgressBar::~ProgressBar() { finish(); }

void ProgressBar::advance(int n, const std::string& note) {
  if (finished_ || total_ == 0) return;
  done_ = std::min(total_, done_ + n);
  draw(note);
}

void ProgressBar::finish() {
  if (finished_) return;
  finished_ = true;
  if (total_ == 0) return;
  if (terminal_) std::fputc('\n', stderr);
  std::fflush(stderr);
}

void ProgressBar::draw(const std::string& note) {
  const int decile = done_ * 10 / total_;
  if (!terminal_ && decile == last_decile_) return;
  last_decile_ = decile;
  constexpr int kWidth = 30;
  const int filled = done_ * kWidth / total_;
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::ostringstream line;
  line << label_ << "  [" << std::string(filled, '#') << std::string(kWidth - filled, '.') << "]  "
       << done_ << '/' << total_;
  line.setf(std::ios::fixed);
  line.precision(1);
  line << "  " << seconds << " s";
  if (!note.empty()) line << "  " << note;
  if (terminal_) {
    std::fprintf(stderr, "\r%s\033[K", line.str().c_str());
  } else {
    std::fprintf(stderr, "%s\n", line.str().c_str());
  }
  std::fflush(stderr);
}

}  // namespace loupe
