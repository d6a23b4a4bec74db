#include "hdr3d/capture/recording_session.h"

#include <thread>

#include "hdr3d/core/error.h"

namespace hdr3d::capture {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point from, Clock::time_point to) {
  return std::chrono::duration<double>(to - from).count();
}

// The report's statistics of a finished recording.
void Summarise(const CaptureController& controller, const RecordingWriter& writer,
               SessionResult* r) {
  r->stats = controller.stats();
  r->steps = controller.steps();
  r->writer = writer.stats();
  for (size_t j = 0; j < r->stats.size(); ++j) {
    const DeviceStats& s = r->stats[j];
    const RecordingCameraIndex& ci = r->index.cameras[j];
    CameraSummary c;
    for (const StreamStats& ss : s.stream) c.missed += ss.missed;
    int64_t first_ts = -1, last_ts = -1, recorded = 0;
    for (const StepRecord& step : r->steps) {
      if (step.device != static_cast<int>(j)) continue;
      if (first_ts < 0) first_ts = step.device_timestamp_us;
      last_ts = step.device_timestamp_us;
      ++recorded;
      if (ci.IsWritten(step.index)) {
        c.written_times_us.push_back(static_cast<int64_t>(step.timestamp_s * 1e6 + 0.5));
      }
    }
    if (recorded > 1 && last_ts > first_ts) {
      c.fps_recorded = (recorded - 1) / ((last_ts - first_ts) * 1e-6);
    }
    r->missed += c.missed;
    r->dropped += ci.dropped_queue + ci.dropped_incomplete;
    r->written += ci.written;
    r->cameras.push_back(std::move(c));
  }
  for (size_t j = 1; j < r->cameras.size(); ++j) {
    SkewStats cross;
    NearestPairs(r->cameras[0].written_times_us, r->cameras[j].written_times_us,
                 controller.options().pair_tolerance_us, &cross);
    r->device_skew.push_back(cross);
  }
}

}  // namespace

SessionResult RunRecording(const SessionOptions& options, FrameSource* source,
                           CaptureController* controller, RecordingWriter* writer,
                           const StopRequests& stop, Clock::time_point start) {
  auto stops = [&] { return stop.count ? stop.count() : 0; };
  SessionResult r;
  controller->Start();
  std::string& stop_reason = r.stop_reason;
  auto last_frame = Clock::now();
  std::optional<Clock::time_point> done_at;
  while (stop_reason.empty()) {
    if (stops() > 0) {
      stop_reason = stop.reason ? stop.reason() : "stop";
      break;
    }
    int device = 0;
    RawFrame frame;
    bool got = false;
    try {
      got = source->Next(options.poll_ms, &device, &frame);
      if (got) controller->OnFrame(device, std::move(frame));
    } catch (const Error& e) {
      r.device_error = e.what();
      stop_reason = "error";
      break;
    }
    const auto now = Clock::now();
    if (got) last_frame = now;
    if (controller->Done()) {
      // Keep reading until the last steps have their partner frames (at most done_grace_s).
      if (!done_at) done_at = now;
      if (controller->Pending() == 0 || Seconds(*done_at, now) > options.done_grace_s) {
        stop_reason = "frames";
      }
    }
    if (options.duration_s > 0 && Seconds(start, now) >= options.duration_s) {
      stop_reason = "duration";
    }
    if (writer->failed()) stop_reason = writer->disk_full() ? "disk full" : "write error";
    if (options.playback &&
        (source->Finished() || Seconds(last_frame, now) > options.playback_silence_s)) {
      stop_reason = "end of playback";
    }
    if (!options.playback && Seconds(last_frame, now) > options.live_silence_s) {
      r.device_error = "no frames from the device for 10 s";
      stop_reason = "error";
    }
  }
  r.recorded_s = Seconds(start, Clock::now());
  // No new steps; give the last ones a moment to receive their partner frames.
  controller->Close();
  if (r.device_error.empty() && !writer->failed()) {
    const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(options.close_grace_s));
    while (controller->Pending() > 0 && Clock::now() < until) {
      int device = 0;
      RawFrame frame;
      try {
        if (source->Next(options.close_poll_ms, &device, &frame)) {
          controller->OnFrame(device, std::move(frame));
        }
      } catch (const Error&) {
        break;
      }
    }
  }
  source->Stop();
  controller->Flush();
  // Let the writers drain the queue; a (further) stop request abandons what is left.
  const int stops_at_stop = stops();
  while (writer->queued() > 0 && !writer->failed() && stops() == stops_at_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(options.drain_poll_ms));
  }
  r.abandoned = stops() != stops_at_stop;
  r.index = writer->Finish(stop_reason, r.abandoned);
  r.total_s = Seconds(start, Clock::now());
  r.write_failed = writer->failed();
  if (r.write_failed) r.write_failure = writer->failure();
  Summarise(*controller, *writer, &r);
  return r;
}

}  // namespace hdr3d::capture
