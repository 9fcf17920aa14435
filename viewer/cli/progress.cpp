#include "viewer/cli/progress.h"

#include <unistd.h>

#include <cstdio>

namespace unscene {

Progress::Progress(std::string label, long total, bool enabled)
    : label_(std::move(label)),
      total_(total),
      enabled_(enabled),
      interactive_(::isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

void Progress::advance(long items) {
  std::lock_guard<std::mutex> lock(mutex_);
  done_ += items;
  const auto now = std::chrono::steady_clock::now();
  if (interactive_ && now - last_draw_ > std::chrono::milliseconds(200)) {
    last_draw_ = now;
    draw(false);
  }
}

void Progress::note(std::string text) {
  std::lock_guard<std::mutex> lock(mutex_);
  note_ = std::move(text);
}

void Progress::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  draw(true);
}

void Progress::draw(bool final_line) {
  if (!enabled_) return;
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = elapsed > 0 ? done_ / elapsed : 0;
  const double left = rate > 0 ? (total_ - done_) / rate : 0;
  constexpr int kWidth = 30;
  const int filled = total_ > 0 ? static_cast<int>(kWidth * done_ / total_) : kWidth;
  std::string bar(filled, '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "\r%s [%s] %ld/%ld  %.1f/s  %s%s%s %.0fs%s", label_.c_str(), bar.c_str(),
               done_, total_, rate, note_.c_str(), note_.empty() ? "" : "  ",
               final_line ? "took" : "left", final_line ? elapsed : left, final_line ? "\n" : "");
  std::fflush(stderr);
}

}  // namespace unscene
