// ThreadPool: a fixed set of threads running posted tasks in order, so gRPC reactors hand
// blocking work (SQLite, fsync, file reads) here instead of blocking a reactor thread.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace symscan::server {

class ThreadPool {
 public:
  explicit ThreadPool(int threads);
  ~ThreadPool();  // runs the tasks already posted, then joins
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;
  void Post(std::function<void()> task);

 private:
  std::mutex mu_;  // guards tasks_, stopping_
  std::condition_variable cv_;
  std::deque<std::function<void()>> tasks_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace symscan::server
