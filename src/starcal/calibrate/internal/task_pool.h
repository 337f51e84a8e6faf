#pragma once
// Internal to the calibrate module: a small pool that runs independent tasks (the model
// selection's cross-validation folds) on worker threads while the caller goes on with its own
// work. Each task's result depends only on its inputs, so the outcome does not depend on the
// thread count; results are collected in submission order.
#include <condition_variable>
#include <deque>
#include <chrono>
#include <functional>
#include <future>
#include <mutex>
#include <thread>
#include <vector>

namespace starcal::calibrate::internal {

class TaskPool {
 public:
  // `threads` counts the caller: threads - 1 workers (none for 1: each task runs in Submit).
  explicit TaskPool(int threads) {
    for (int t = 1; t < threads; ++t) workers_.emplace_back([this] { Work(); });
  }
  ~TaskPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& w : workers_) w.join();
  }
  TaskPool(const TaskPool&) = delete;
  TaskPool& operator=(const TaskPool&) = delete;

  // Queues `task` (run at once without workers); its exception, if any, is rethrown by Get.
  template <typename T>
  std::future<T> Submit(std::function<T()> task) {
    auto job = std::make_shared<std::packaged_task<T()>>(std::move(task));
    std::future<T> result = job->get_future();
    if (workers_.empty()) {
      (*job)();
      return result;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      queue_.emplace_back([job] { (*job)(); });
    }
    wake_.notify_one();
    return result;
  }

  // The result of a submitted task; the caller runs queued tasks while it waits.
  template <typename T>
  T Get(std::future<T>& f) {
    while (f.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
      std::function<void()> job;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!queue_.empty()) {
          job = std::move(queue_.front());
          queue_.pop_front();
        }
      }
      if (job) job();
      else f.wait();
    }
    return f.get();
  }

 private:
  void Work() {
    for (;;) {
      std::function<void()> job;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [this] { return stop_ || !queue_.empty(); });
        if (queue_.empty()) return;
        job = std::move(queue_.front());
        queue_.pop_front();
      }
      job();
    }
  }

  std::vector<std::thread> workers_;
  std::deque<std::function<void()>> queue_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
};

}  // namespace starcal::calibrate::internal
