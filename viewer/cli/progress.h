// A progress bar on stderr for long work: items done, rate and time left. It redraws at
// most a few times a second, and only when stderr is a terminal prints more than the end.
#pragma once

#include <chrono>
#include <mutex>
#include <string>

namespace unscene {

class Progress {
 public:
  // A disabled bar prints nothing at all.
  Progress(std::string label, long total, bool enabled = true);
  void advance(long items = 1);
  // Text shown after the rate (a trainer's latest metrics).
  void note(std::string text);
  void finish();

 private:
  void draw(bool final_line);

  std::string label_;
  std::string note_;
  long total_;
  long done_ = 0;
  bool enabled_;
  bool interactive_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  std::mutex mutex_;
};

}  // namespace unscene
