#pragma once
// One recording of hdr3d-capture, device-independent: reads frames from a FrameSource into the
// CaptureController (which hands complete frame sets to the RecordingWriter) until a stop rule
// fires, then lets the last steps find their partner frames, stops the streams, drains the
// writer and writes the final index. Returns the recording's statistics for the report. Tested
// with an in-memory frame source (tests/capture/recording_session_test.cc).
//
// Stop rules, checked after every read (the first that fires names the stop):
//   a stop request (a signal)        -> its reason ("SIGINT", "SIGTERM"), checked first
//   the source throws an Error       -> "error" (device_error = its message)
//   every device recorded `frames`   -> "frames", once no step waits for a partner frame or
//                                       `done_grace_s` after the last step
//   `duration_s` > 0 has passed      -> "duration"
//   the writer failed                -> "disk full" or "write error"
//   playback: the file has ended, or no frame for `playback_silence_s` -> "end of playback"
//   live: no frame for `live_silence_s` -> "error" ("no frames from the device for 10 s")
// A further stop request while the writer drains its queue abandons what is still queued.

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "hdr3d/capture/capture_controller.h"
#include "hdr3d/capture/capture_types.h"
#include "hdr3d/capture/frame_pairing.h"
#include "hdr3d/capture/recording_index.h"
#include "hdr3d/capture/recording_writer.h"

namespace hdr3d::capture {

struct SessionOptions {
  bool playback = false;
  double duration_s = 0;          // 0 = no limit
  double done_grace_s = 1;        // after the last step, wait this long for partner frames
  double playback_silence_s = 3;  // a playback without a frame this long has ended
  double live_silence_s = 10;     // a live device without a frame this long has failed
  double close_grace_s = 0.3;     // after the stop, partner frames are read this long
  int poll_ms = 100;              // FrameSource::Next time-out while recording
  int close_poll_ms = 20;         // ... and after the stop
  int drain_poll_ms = 20;         // how often the writer's queue is checked after the stop
};

// Stop requests from outside (a signal handler): how many so far, and the stop reason of a
// request ("SIGINT", "SIGTERM"). Empty functions = none.
struct StopRequests {
  std::function<int()> count;
  std::function<std::string()> reason;
};

// Per camera (in the order of the controller's devices).
struct CameraSummary {
  int64_t missed = 0;  // frames lost before they were read, over its streams
  // Steps recorded per second of device time, from the first to the last step (needs two steps
  // at different times).
  std::optional<double> fps_recorded;
  std::vector<int64_t> written_times_us;  // timestamp_s of every written step, microseconds
};

struct SessionResult {
  RecordingIndex index;       // the final index (RecordingWriter::Finish)
  std::string stop_reason;    // the rule that stopped the loop ("" never: see above)
  std::string device_error;   // "" = none
  bool write_failed = false;  // RecordingWriter::failed()
  std::string write_failure;  // RecordingWriter::failure()
  bool abandoned = false;     // a further stop request abandoned the writer's queue
  double recorded_s = 0;      // start to the stop
  double total_s = 0;         // start to the final index
  std::vector<DeviceStats> stats;
  std::vector<StepRecord> steps;
  WriterStats writer;
  std::vector<CameraSummary> cameras;
  // The skew between camera 0 and camera j (j = 1, 2, ...): each written step of camera 0 with
  // the nearest written step of camera j within the pairing tolerance.
  std::vector<SkewStats> device_skew;
  int64_t written = 0, dropped = 0, missed = 0;  // totals over the cameras

  bool failed() const { return write_failed || !device_error.empty(); }
};

// Runs a recording. `controller` must not have been started; the source's streams run. `start`
// is when the recording started (for recorded_s, total_s and `duration_s`).
SessionResult RunRecording(const SessionOptions& options, FrameSource* source,
                           CaptureController* controller, RecordingWriter* writer,
                           const StopRequests& stop, std::chrono::steady_clock::time_point start);

}  // namespace hdr3d::capture
