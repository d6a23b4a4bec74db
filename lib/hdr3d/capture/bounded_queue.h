#pragma once
// A bounded multi-producer, multi-consumer queue that never grows past its capacity. A live
// producer (a camera) cannot wait, so TryPush refuses an item when the queue is full and counts
// it: a slow consumer (a slow disk) costs counted, visible drops, never memory or silent loss.
// A producer that can wait (file playback) uses Push, which blocks instead.

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <mutex>
#include <optional>
#include <vector>

namespace hdr3d::capture {

template <typename T>
class BoundedQueue {
 public:
  explicit BoundedQueue(size_t capacity) : capacity_(capacity < 1 ? 1 : capacity) {}
  BoundedQueue(const BoundedQueue&) = delete;
  BoundedQueue& operator=(const BoundedQueue&) = delete;

  // Enqueues without waiting. Returns false, counting a drop, when the queue is full or closed.
  bool TryPush(T item) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_ || items_.size() >= capacity_) {
      ++dropped_;
      return false;
    }
    Enqueue(std::move(item));
    return true;
  }

  // Enqueues, waiting while the queue is full. Returns false (no drop counted) once closed.
  bool Push(T item) {
    std::unique_lock<std::mutex> lock(mutex_);
    not_full_.wait(lock, [&] { return closed_ || items_.size() < capacity_; });
    if (closed_) return false;
    Enqueue(std::move(item));
    return true;
  }

  // Dequeues, waiting for an item. Returns nullopt once the queue is closed and empty.
  std::optional<T> Pop() {
    std::unique_lock<std::mutex> lock(mutex_);
    not_empty_.wait(lock, [&] { return closed_ || !items_.empty(); });
    if (items_.empty()) return std::nullopt;
    T item = std::move(items_.front());
    items_.pop_front();
    not_full_.notify_one();
    return item;
  }

  // No more pushes; consumers drain what is queued, then Pop returns nullopt.
  void Close() {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
    not_empty_.notify_all();
    not_full_.notify_all();
  }

  // Removes and returns everything queued (to abandon it at a forced stop).
  std::vector<T> TakeAll() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<T> out;
    for (T& item : items_) out.push_back(std::move(item));
    items_.clear();
    not_full_.notify_all();
    return out;
  }

  size_t capacity() const { return capacity_; }
  size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return items_.size();
  }
  size_t dropped() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }
  size_t pushed() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return pushed_;
  }
  // The most items ever queued at once.
  size_t high_water() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return high_water_;
  }

 private:
  void Enqueue(T item) {
    items_.push_back(std::move(item));
    ++pushed_;
    if (items_.size() > high_water_) high_water_ = items_.size();
    not_empty_.notify_one();
  }

  const size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable not_empty_, not_full_;
  std::deque<T> items_;
  bool closed_ = false;
  size_t dropped_ = 0, pushed_ = 0, high_water_ = 0;
};

}  // namespace hdr3d::capture
