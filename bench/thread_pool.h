// A small persistent thread pool that serves hbeo's ParallelFor hook
// (options.h): workers - 1 threads plus the calling thread as worker 0. The
// runtime starts no thread itself; this is the caller's side, for the
// benchmarks. Worker w runs the indices w, w + W, ... of each call.
#pragma once
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

#include "hbeo/options.h"

namespace hbeo::bench {

class ThreadPool {
 public:
  explicit ThreadPool(int workers) : workers_(workers) {
    for (int w = 1; w < workers_; ++w) threads_.emplace_back([this, w] { loop(w); });
  }
  ~ThreadPool() {
    {
      std::lock_guard<std::mutex> l(m_);
      stop_ = true;
      ++generation_;
    }
    cv_.notify_all();
    for (auto& t : threads_) t.join();
  }
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int workers() const { return workers_; }

  // hbeo::ParallelFor: ctx is the pool.
  static void parallel_for(void* ctx, int n, ParallelTask task, void* task_ctx) {
    static_cast<ThreadPool*>(ctx)->run(n, task, task_ctx);
  }

 private:
  void run(int n, ParallelTask task, void* task_ctx) {
    {
      std::lock_guard<std::mutex> l(m_);
      n_ = n;
      task_ = task;
      task_ctx_ = task_ctx;
      pending_ = workers_ - 1;
      ++generation_;
    }
    cv_.notify_all();
    for (int i = 0; i < n; i += workers_) task(task_ctx, i, 0);
    std::unique_lock<std::mutex> l(m_);
    done_.wait(l, [this] { return pending_ == 0; });
  }

  void loop(int w) {
    unsigned seen = 0;
    for (;;) {
      int n;
      ParallelTask task;
      void* ctx;
      {
        std::unique_lock<std::mutex> l(m_);
        cv_.wait(l, [&] { return generation_ != seen; });
        seen = generation_;
        if (stop_) return;
        n = n_;
        task = task_;
        ctx = task_ctx_;
      }
      for (int i = w; i < n; i += workers_) task(ctx, i, w);
      {
        std::lock_guard<std::mutex> l(m_);
        if (--pending_ == 0) done_.notify_one();
      }
    }
  }

  const int workers_;
  std::vector<std::thread> threads_;
  std::mutex m_;
  std::condition_variable cv_, done_;
  unsigned generation_ = 0;
  bool stop_ = false;
  int n_ = 0, pending_ = 0;
  ParallelTask task_ = nullptr;
  void* task_ctx_ = nullptr;
};

}  // namespace hbeo::bench
