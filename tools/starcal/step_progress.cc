#include "step_progress.h"

#include <unistd.h>

#include <cstdio>

namespace starcal::cli {

namespace {
constexpr std::chrono::seconds kFirstShown{2};  // steps shorter than this print nothing
}

StepProgress::StepProgress(std::string label, bool quiet)
    : label_(std::move(label)), start_(std::chrono::steady_clock::now()) {
  if (!quiet && ::isatty(STDERR_FILENO) != 0) ticker_ = std::thread([this] { Tick(); });
}

void StepProgress::Tick() {
  std::unique_lock<std::mutex> lock(mutex_);
  auto next = start_ + kFirstShown;
  while (!done_cv_.wait_until(lock, next, [this] { return done_; })) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    std::fprintf(stderr, "\r%s: %.0f s", label_.c_str(), s);
    std::fflush(stderr);
    printed_ = true;
    next += std::chrono::seconds(1);
  }
}

StepProgress::~StepProgress() {
  if (!ticker_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    done_ = true;
  }
  done_cv_.notify_all();
  ticker_.join();
  if (printed_) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    std::fprintf(stderr, "\r%s: done in %.1f s\n", label_.c_str(), s);
  }
}

}  // namespace starcal::cli
