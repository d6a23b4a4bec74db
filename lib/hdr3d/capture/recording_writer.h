#pragma once
// Writes a recording as it arrives, in the capture layout hdr3d-synth writes
// (docs/capture-layout.md): OUT/<camera>/NNNNNN.{colour,depth,ir}.png and NNNNNN.yaml, with the
// existing writers (every file atomic, the frame YAML last), plus the index OUT/recording.yaml.
//
// Frame sets wait in a bounded queue for the writer threads. When the queue is full a live
// recording drops the new set and counts it (Submit returns false): a slow disk costs visible,
// counted drops, never unbounded memory. A playback instead waits (block_when_full). When a write
// fails (a full disk, or free space below the reserve), the writer removes the partial frame's
// files, stops accepting frames and records the reason; the final index then covers exactly the
// frames whose files are all in place.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "hdr3d/capture/bounded_queue.h"
#include "hdr3d/capture/capture_types.h"
#include "hdr3d/capture/recording_index.h"

namespace hdr3d::capture {

struct WriterOptions {
  std::string out;  // the capture folder; created if missing
  size_t queue_capacity = 32;
  int threads = 2;
  bool block_when_full = false;   // wait for room instead of dropping (playback)
  double index_interval_s = 1.0;  // how often the index is rewritten while recording
  // Stop (as for a full disk) when the file system has less free space than this before a frame.
  uint64_t min_free_bytes = 0;
  double simulated_write_delay_ms = 0;  // testing: a slow disk (sleep before every frame set)
};

struct WriterStats {
  int64_t submitted = 0, written = 0;
  int64_t dropped_queue = 0;       // refused: the queue was full
  int64_t dropped_incomplete = 0;  // skipped by the controller
  int64_t discarded_at_stop = 0;   // queued when a forced stop or a failure abandoned them
  size_t queue_capacity = 0, queue_high_water = 0;
  uint64_t bytes = 0;
  double write_s_total = 0, write_s_max = 0;  // wall time per frame set
};

class RecordingWriter : public FrameSetSink {
 public:
  // `index` names the cameras (FrameSet::device indexes index.cameras) and the recording's
  // settings; its per-camera counts are maintained here. Writes the initial index. Throws
  // RuntimeError when the folder cannot be created.
  RecordingWriter(WriterOptions options, RecordingIndex index);
  ~RecordingWriter() override;
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  bool Submit(FrameSet&& set) override;
  void Skip(int device, int64_t index) override;

  // Stops accepting frames, writes what is queued (or, with `discard_queued`, abandons it) and
  // waits for the writer threads; then writes the final index (complete: 1, `stop_reason`, or
  // the failure's reason when a write failed) and returns it. Idempotent.
  RecordingIndex Finish(const std::string& stop_reason, bool discard_queued);

  // A write failed or the disk is (nearly) full: the recording must stop.
  bool failed() const { return failed_.load(); }
  bool disk_full() const { return disk_full_.load(); }
  std::string failure() const;
  // The final index could not be written (the previous one is in place).
  const std::string& index_error() const { return index_error_; }
  WriterStats stats() const;
  size_t queued() const { return queue_.size(); }
  std::string index_path() const { return options_.out + "/recording.yaml"; }

  // Testing: runs before each frame set is written; a throw simulates a failing disk.
  void SetWriteHook(std::function<void(const FrameSet&)> hook) { hook_ = std::move(hook); }

 private:
  struct CameraState {
    std::set<int64_t> written_ahead;        // written frames not yet in the settled prefix
    std::map<int64_t, bool> dropped_ahead;  // dropped (true = queue, false = incomplete)
  };
  void WorkerLoop();
  void WriteSet(const FrameSet& set, uint64_t* bytes);
  void MarkWritten(int device, int64_t index);
  void MarkDropped(int device, int64_t index, bool queue);
  void AdvanceLocked(int device);
  void Fail(const std::string& message, bool disk_full);
  void WriteIndexLocked(bool final_index);
  uint64_t FreeBytes() const;

  WriterOptions options_;
  BoundedQueue<FrameSet> queue_;
  std::vector<std::thread> workers_;
  std::function<void(const FrameSet&)> hook_;

  mutable std::mutex state_mutex_;  // index_, cameras_, stats_, failure_
  RecordingIndex index_;
  std::vector<CameraState> cameras_;
  WriterStats stats_;
  std::string failure_;
  std::string index_error_;
  std::chrono::steady_clock::time_point last_index_write_;
  std::atomic<bool> failed_{false}, disk_full_{false};
  bool finished_ = false;
  uint64_t largest_set_bytes_ = 0;
};

}  // namespace hdr3d::capture
