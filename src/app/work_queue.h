#pragma once
// A bounded queue between the thread that reads frames (video decoding is
// sequential) and the workers that decode them, so that a long video is
// never held in memory whole.
#include <condition_variable>
#include <deque>
#include <mutex>

namespace guidepath::app {

template <class T>
class WorkQueue {
 public:
  explicit WorkQueue(std::size_t capacity) : cap_(capacity) {}
  void push(T item) {
    std::unique_lock<std::mutex> l(m_);
    not_full_.wait(l, [&] { return q_.size() < cap_; });
    q_.push_back(std::move(item));
    not_empty_.notify_one();
  }
  // False when the queue is closed and empty.
  bool pop(T& item) {
    std::unique_lock<std::mutex> l(m_);
    not_empty_.wait(l, [&] { return !q_.empty() || closed_; });
    if (q_.empty()) return false;
    item = std::move(q_.front());
    q_.pop_front();
    not_full_.notify_one();
    return true;
  }
  void close() {
    std::lock_guard<std::mutex> l(m_);
    closed_ = true;
    not_empty_.notify_all();
  }

 private:
  std::size_t cap_;
  std::deque<T> q_;
  bool closed_ = false;
  std::mutex m_;
  std::condition_variable not_full_, not_empty_;
};

}  // namespace guidepath::app
