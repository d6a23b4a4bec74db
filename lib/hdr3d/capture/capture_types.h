#pragma once
// The in-memory types of live capture: frames as they come off a device's streams, and the frame
// sets (one colour + depth + IR frame of one sequence step) that are written to disk.

#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hdr3d/capture/exposure_sequence.h"

namespace hdr3d::capture {

enum class StreamKind { kColour = 0, kDepth = 1, kIr = 2 };

const char* ToString(StreamKind kind);  // "colour", "depth", "ir"
// "colour" (or "color"), "depth", "ir"; throws InputError naming `option` otherwise.
StreamKind ParseStreamKind(const std::string& name, const std::string& option);
// "colour,depth": distinct kinds in the given order; throws InputError naming `option`.
std::vector<StreamKind> ParseStreamList(const std::string& text, const std::string& option);

// One frame as a stream delivered it.
struct RawFrame {
  StreamKind stream = StreamKind::kColour;
  int64_t timestamp_us = 0;  // device clock (OpenNI: microseconds, per device)
  int64_t frame_index = 0;   // the stream's frame counter (gaps = frames lost before reading)
  double host_time_s = 0;    // arrival, steady clock seconds since the session started
  cv::Mat image;             // colour CV_8UC3 (B G R), depth CV_16UC1 raw codes, IR CV_16UC1
  // The exposure and gain the device reports it applied to this very frame, when it can.
  std::optional<ExposureSetting> applied;
};

// What every frame of one sequence step of one device becomes on disk.
struct FrameSet {
  int device = 0;
  std::string camera;      // rig camera name = folder name
  int64_t index = 0;       // the step number: NNNNNN of the files
  double timestamp_s = 0;  // the master frame's device time, on the session's common clock
  int64_t device_timestamp_us = 0;
  int64_t frame_index = 0;  // the master frame's device frame counter
  double nd_transmission = 1;
  std::optional<RawFrame> colour, depth, ir;
  // The exposure in force for the colour sensor and for the IR sensor (depth and IR), and
  // whether it is known (read back from the device or set by the sequencer) or assumed nominal.
  ExposureSetting colour_setting, ir_setting;
  bool colour_known = false, ir_known = false;
  double colour_k = 1, ir_k = 1;
  int64_t max_skew_us = 0;  // largest |timestamp difference| between the set's frames
};

// A frame seen on a stream, for the .oni side-car (oni_frame_log.h).
struct FrameLogEntry {
  int64_t timestamp_us = 0, frame_index = 0;
  uint64_t hash = 0;
  ExposureSetting setting;
  bool known = false;
};

// Delivers the frames of a recording's devices (the OpenNI2 frame pump, which also reads the
// project's test driver; in-memory fakes in tests).
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Waits up to `timeout_ms` for a frame; false on time-out. `device` indexes the devices. Throws
  // Error when a device fails.
  virtual bool Next(int timeout_ms, int* device, RawFrame* frame) = 0;
  // A playback has delivered every frame of its file (never true for live devices).
  virtual bool Finished() const = 0;
  // Stops the streams (finishing any .oni file being recorded). Idempotent.
  virtual void Stop() = 0;
};

// Receives the frame sets of a recording (the recording writer).
class FrameSetSink {
 public:
  virtual ~FrameSetSink() = default;
  // Takes a frame set; false when it was dropped (a full queue, or the writer has stopped).
  virtual bool Submit(FrameSet&& set) = 0;
  // Step `index` of `device` will never be submitted (its frames were incomplete).
  virtual void Skip(int device, int64_t index) = 0;
};

}  // namespace hdr3d::capture
