#include "hdr3d/capture/recording_writer.h"

#include <sys/statvfs.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "hdr3d/core/error.h"
#include "hdr3d/io/capture_layout.h"

namespace hdr3d::capture {
namespace fs = std::filesystem;

RecordingWriter::RecordingWriter(WriterOptions options, RecordingIndex index)
    : options_(std::move(options)), queue_(options_.queue_capacity), index_(std::move(index)) {
  std::error_code ec;
  fs::create_directories(options_.out, ec);
  if (!fs::is_directory(options_.out)) {
    throw RuntimeError(options_.out, "cannot create the output folder");
  }
  for (const RecordingCameraIndex& c : index_.cameras) {
    fs::create_directories(fs::path(options_.out) / c.name, ec);
    if (!fs::is_directory(fs::path(options_.out) / c.name)) {
      throw RuntimeError(options_.out + "/" + c.name, "cannot create the camera folder");
    }
  }
  cameras_.resize(index_.cameras.size());
  stats_.queue_capacity = queue_.capacity();
  index_.complete = false;
  index_.stop_reason = "recording";
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    WriteIndexLocked(false);
    if (!index_error_.empty()) throw RuntimeError(index_path(), index_error_);
  }
  last_index_write_ = std::chrono::steady_clock::now();
  const int threads = options_.threads < 1 ? 1 : options_.threads;
  for (int i = 0; i < threads; ++i) workers_.emplace_back([this] { WorkerLoop(); });
}

RecordingWriter::~RecordingWriter() {
  if (!finished_) {
    try {
      Finish("error", true);
    } catch (...) {
    }
  }
}

bool RecordingWriter::Submit(FrameSet&& set) {
  const int device = set.device;
  const int64_t index = set.index;
  if (device < 0 || device >= static_cast<int>(cameras_.size())) {
    throw RuntimeError("recording", "frame set of an unknown camera");
  }
  bool ok = false;
  if (!failed_.load()) {
    ok = options_.block_when_full ? queue_.Push(std::move(set)) : queue_.TryPush(std::move(set));
  }
  std::lock_guard<std::mutex> lock(state_mutex_);
  ++stats_.submitted;
  if (!ok && !failed_.load()) {
    ++stats_.dropped_queue;
    cameras_[device].dropped_ahead[index] = true;
    AdvanceLocked(device);
  }
  stats_.queue_high_water = queue_.high_water();
  return ok;
}

void RecordingWriter::Skip(int device, int64_t index) {
  std::lock_guard<std::mutex> lock(state_mutex_);
  ++stats_.dropped_incomplete;
  cameras_.at(device).dropped_ahead[index] = false;
  AdvanceLocked(device);
}

void RecordingWriter::AdvanceLocked(int device) {
  RecordingCameraIndex& c = index_.cameras[device];
  CameraState& s = cameras_[device];
  while (true) {
    if (s.written_ahead.count(c.settled)) {
      s.written_ahead.erase(c.settled);
      ++c.written;
    } else if (auto it = s.dropped_ahead.find(c.settled); it != s.dropped_ahead.end()) {
      if (it->second) {
        ++c.dropped_queue;
      } else {
        ++c.dropped_incomplete;
      }
      if (!c.dropped.empty() && c.dropped.back().second == c.settled - 1) {
        c.dropped.back().second = c.settled;
      } else {
        c.dropped.emplace_back(c.settled, c.settled);
      }
      s.dropped_ahead.erase(it);
    } else {
      break;
    }
    ++c.settled;
  }
}

uint64_t RecordingWriter::FreeBytes() const {
  struct statvfs st;
  if (statvfs(options_.out.c_str(), &st) != 0) return UINT64_MAX;
  return static_cast<uint64_t>(st.f_bavail) * static_cast<uint64_t>(st.f_frsize);
}

void RecordingWriter::WriteSet(const FrameSet& set, uint64_t* bytes) {
  if (hook_) hook_(set);
  FrameInfo info;
  info.camera = set.camera;
  info.index = static_cast<int>(set.index);
  info.timestamp_s = set.timestamp_s;
  info.nd_transmission = set.nd_transmission;
  info.colour_exposure_k = set.colour ? set.colour_k : 1.0;
  if (set.colour && set.colour_known) {
    info.exposure_time_s = set.colour_setting.exposure_ms * 1e-3;
    info.gain = set.colour_setting.gain / 100.0;
  }
  info.ir_exposure_k = set.ir_k;
  FrameImages images;
  if (set.colour) {
    info.colour_bits = set.colour->image.depth() == CV_8U ? 8 : 16;
    images.colour = &set.colour->image;
  }
  if (set.depth) images.depth = &set.depth->image;
  if (set.ir) images.ir = &set.ir->image;
  *bytes += WriteFrame((fs::path(options_.out) / set.camera).string(), info, images);
}

void RecordingWriter::Fail(const std::string& message, bool disk_full) {
  std::lock_guard<std::mutex> lock(state_mutex_);
  if (failed_.load()) return;
  failure_ = message;
  disk_full_ = disk_full;
  failed_ = true;
}

std::string RecordingWriter::failure() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return failure_;
}

void RecordingWriter::WorkerLoop() {
  while (std::optional<FrameSet> set = queue_.Pop()) {
    if (failed_.load()) {
      std::lock_guard<std::mutex> lock(state_mutex_);
      ++stats_.discarded_at_stop;
      continue;
    }
    if (options_.simulated_write_delay_ms > 0) {
      std::this_thread::sleep_for(
          std::chrono::duration<double, std::milli>(options_.simulated_write_delay_ms));
    }
    if (options_.min_free_bytes > 0) {
      const uint64_t free = FreeBytes();
      if (free < options_.min_free_bytes) {
        Fail(options_.out + ": disk nearly full (" + std::to_string(free >> 20) +
                 " MiB free, below the reserve of " +
                 std::to_string(options_.min_free_bytes >> 20) + " MiB): recording stopped",
             true);
        std::lock_guard<std::mutex> lock(state_mutex_);
        ++stats_.discarded_at_stop;
        continue;
      }
    }
    const auto start = std::chrono::steady_clock::now();
    uint64_t bytes = 0;
    try {
      WriteSet(*set, &bytes);
    } catch (const std::exception& e) {
      const uint64_t free = FreeBytes();
      uint64_t need = 0;
      {
        std::lock_guard<std::mutex> lock(state_mutex_);
        need = std::max<uint64_t>(2 * largest_set_bytes_, uint64_t{1} << 20);
      }
      const bool full = free < need;
      Fail(std::string(e.what()) +
               (full ? " (disk full: " + std::to_string(free >> 10) + " KiB free)" : "") +
               ": recording stopped",
           full);
      std::lock_guard<std::mutex> lock(state_mutex_);
      ++stats_.discarded_at_stop;
      continue;
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::lock_guard<std::mutex> lock(state_mutex_);
    ++stats_.written;
    stats_.bytes += bytes;
    largest_set_bytes_ = std::max(largest_set_bytes_, bytes);
    stats_.write_s_total += seconds;
    stats_.write_s_max = std::max(stats_.write_s_max, seconds);
    cameras_[set->device].written_ahead.insert(set->index);
    AdvanceLocked(set->device);
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last_index_write_).count() >=
        options_.index_interval_s) {
      last_index_write_ = now;
      WriteIndexLocked(false);
    }
  }
}

void RecordingWriter::WriteIndexLocked(bool final_index) {
  RecordingIndex copy = index_;
  copy.complete = final_index;
  try {
    WriteRecordingIndex(index_path(), copy);
    index_error_.clear();
  } catch (const std::exception& e) {
    index_error_ = e.what();
  }
}

RecordingIndex RecordingWriter::Finish(const std::string& stop_reason, bool discard_queued) {
  if (finished_) {
    std::lock_guard<std::mutex> lock(state_mutex_);
    return index_;
  }
  finished_ = true;
  if (discard_queued) {
    std::vector<FrameSet> abandoned = queue_.TakeAll();
    std::lock_guard<std::mutex> lock(state_mutex_);
    for (const FrameSet& s : abandoned) {
      ++stats_.discarded_at_stop;
      if (!failed_.load()) {
        cameras_[s.device].dropped_ahead[s.index] = true;
        AdvanceLocked(s.device);
      }
    }
  }
  queue_.Close();
  for (std::thread& t : workers_) t.join();
  workers_.clear();
  std::lock_guard<std::mutex> lock(state_mutex_);
  stats_.queue_high_water = queue_.high_water();
  if (failed_.load()) {
    // Frames written out of order beyond the failed one are not part of the recording: remove
    // them so that the folder holds exactly what the index lists.
    for (size_t c = 0; c < cameras_.size(); ++c) {
      const std::string dir = (fs::path(options_.out) / index_.cameras[c].name).string();
      for (int64_t i : cameras_[c].written_ahead) RemoveFrameFiles(dir, i);
      cameras_[c].written_ahead.clear();
    }
    index_.stop_reason = disk_full_.load() ? "disk full" : "write error";
  } else {
    index_.stop_reason = stop_reason;
  }
  index_.complete = true;
  WriteIndexLocked(true);
  return index_;
}

WriterStats RecordingWriter::stats() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  WriterStats s = stats_;
  s.queue_high_water = queue_.high_water();
  return s;
}

}  // namespace hdr3d::capture
