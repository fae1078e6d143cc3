#pragma once
// Progress of a long command on stderr: "label  [#####.....]  12/40  3.1 s". On a terminal the
// line is redrawn in place; otherwise (CI logs, pipes) a line is written at every 10 % so logs
// stay short. Silent when total is 0.
#include <chrono>
#include <string>

namespace loupe {

class ProgressBar {
 public:
  ProgressBar(std::string label, int total);
  ~ProgressBar();  // finishes the line if finish() was not called
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  void advance(int n = 1, const std::string& note = "");
  void finish();
  int done() const { return done_; }

 private:
  void draw(const std::string& note);

  std::string label_;
  int total_;
  int done_ = 0;
  int last_decile_ = -1;
  bool finished_ = false;
  bool terminal_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace loupe
