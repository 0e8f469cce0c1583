// A fixed set of worker threads that run one indexed job over [0, count) at a time: the caller
// takes part as worker 0, so a pool of one thread runs everything inline. Indices are handed out
// by an atomic counter; run() returns when all are done. Shared by planner/nlp (the intervals)
// and planner/solver (the condensed KKT solver); not part of mcpc's interface.
#pragma once

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

namespace mcpc::planner::detail {

class ThreadPool {
 public:
  explicit ThreadPool(int threads) : size_(std::max(1, threads)) {
    for (int w = 1; w < size_; ++w) workers_.emplace_back([this, w] { loop(w); });
  }
  ~ThreadPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
      ++generation_;
    }
    wake_.notify_all();
    for (std::thread& t : workers_) t.join();
  }
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return size_; }

  // Calls job(index, worker) for every index in [0, count), worker in [0, size()). The job is
  // called through a pointer to it and a plain function, never copied: run() allocates nothing.
  template <typename Job>
  void run(int count, const Job& job) {
    if (size_ == 1 || count <= 1) {
      for (int i = 0; i < count; ++i) job(i, 0);
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      job_ = &job;
      call_ = [](const void* f, int index, int worker) {
        (*static_cast<const Job*>(f))(index, worker);
      };
      count_ = count;
      next_.store(0);
      busy_ = size_ - 1;
      ++generation_;
    }
    wake_.notify_all();
    work(0);
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return busy_ == 0; });
    job_ = nullptr;
    call_ = nullptr;
  }

 private:
  void work(int worker) {
    for (int i = next_.fetch_add(1); i < count_; i = next_.fetch_add(1)) call_(job_, i, worker);
  }
  void loop(int worker) {
    long seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return generation_ != seen; });
        seen = generation_;
        if (stop_) return;
      }
      work(worker);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        --busy_;
      }
      done_.notify_one();
    }
  }

  int size_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const void* job_ = nullptr;
  void (*call_)(const void*, int, int) = nullptr;
  int count_ = 0;
  std::atomic<int> next_{0};
  int busy_ = 0;
  long generation_ = 0;
  bool stop_ = false;
};

}  // namespace mcpc::planner::detail
