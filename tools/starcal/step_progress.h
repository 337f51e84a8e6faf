#pragma once
// Progress of a step without a frame count (simulation, joint fit, analyses, report): on a
// terminal, once the step has run 2 s, an elapsed-time line on stderr refreshed every second,
// closed with the step's duration. Silent when stderr is not a terminal or with --quiet.
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

namespace starcal::cli {

// Shows "<label>: N s" while alive (RAII: the destructor ends the line).
class StepProgress {
 public:
  StepProgress(std::string label, bool quiet);
  ~StepProgress();
  StepProgress(const StepProgress&) = delete;
  StepProgress& operator=(const StepProgress&) = delete;

 private:
  void Tick();
  std::string label_;
  std::chrono::steady_clock::time_point start_;
  std::mutex mutex_;
  std::condition_variable done_cv_;
  bool done_ = false, printed_ = false;
  std::thread ticker_;
};

}  // namespace starcal::cli
