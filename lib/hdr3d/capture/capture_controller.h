#pragma once
// The device-independent core of hdr3d-capture: sequences the exposures of each device frame by
// frame, decides which frames belong to which sequence step, pairs the frames of a device's
// streams by timestamp, and hands complete frame sets to a sink (the recording writer). It knows
// nothing of OpenNI: a device is an ExposureControl plus the frames it delivers, so the logic is
// tested with in-memory fakes (tests/capture/capture_test.cc) and driven by OpenNI in the tool.
//
// Sequencing protocol, per device. Step s asks for setting S(s) (ExposureSequence::At). A frame of
// the master stream (the first of the device's streams) is recorded as step s only when the
// setting in force for it equals what the device accepted for S(s) (its read-back); otherwise it
// is a "settling" frame: counted, not recorded. The setting in force for a frame is the one the
// device reports for that very frame (RawFrame::applied, when the driver can tell), or else the
// last setting applied while handling an earlier frame: a setting made after a frame with
// timestamp t is assumed to hold for frames later than t (plus `settle_frames` frames discarded
// after each change, for devices that apply settings late). After recording step s the next
// setting is applied at once, so that an alternating sequence changes exposure on every frame.
// Devices ignore settings until their streams run: the first setting is applied on the first
// master frame after Start(), and that frame is settling.

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include "hdr3d/capture/capture_types.h"
#include "hdr3d/capture/exposure_sequence.h"
#include "hdr3d/capture/frame_pairing.h"

namespace hdr3d::capture {

// The exposure controls of one device (OpenNI in the tool, a fake in tests).
class ExposureControl {
 public:
  virtual ~ExposureControl() = default;
  // Whether the sensor behind `stream` takes manual exposure and gain (depth and IR share the
  // IR sensor).
  virtual bool CanControl(StreamKind stream) const = 0;
  // Sets exposure and gain of the sensor behind `stream`. Returns what the device reports it now
  // holds, or nullopt when it cannot be read back (the request is then assumed). Throws
  // RuntimeError when the device refuses.
  virtual std::optional<ExposureSetting> Apply(StreamKind stream,
                                               const ExposureSetting& setting) = 0;
};

struct DeviceSetup {
  std::string camera;               // rig camera name (folder)
  std::vector<StreamKind> streams;  // streams[0] is the master
  double nd_transmission = 1;       // the ND filter in front of the whole camera; 1 = none
  // nullptr: passive (playback, or auto exposure): every master frame is a step and the setting
  // in force is RawFrame::applied when known.
  ExposureControl* control = nullptr;
  bool control_ir = true;  // sequence the IR sensor too (when the device allows it)
};

struct ControllerOptions {
  ExposureSequence sequence;
  double nominal_exposure_ms = 16;  // the exposure time of k = 1 (at unity gain)
  int settle_frames = 0;            // master frames discarded after each setting change
  int64_t frames = 0;               // steps to record per device; 0 = until stopped
  int64_t pair_tolerance_us = 16667;
  // A device that never shows the requested setting for this many master frames in a row is an
  // error (it ignores manual exposure).
  int max_settle_frames = 90;
  // Keep a per-stream log of every frame seen (timestamp, frame counter, content hash, setting in
  // force): what an .oni recording needs to be played back with its exposures.
  bool log_frames = false;
};

// One step of one device, for the report.
struct StepRecord {
  int device = 0;
  int64_t index = 0;
  int64_t device_timestamp_us = 0, frame_index = 0;
  double timestamp_s = 0;
  ExposureSetting colour_setting, ir_setting;
  bool colour_known = false, ir_known = false;
  double colour_k = 1, ir_k = 1;
  int64_t max_skew_us = 0;
  bool complete = true;   // false: a stream's frame was missing, the step was skipped
  bool submitted = true;  // false: the sink dropped it (queue full)
};

struct StreamStats {
  int64_t received = 0;  // frames read from the stream
  int64_t missed = 0;    // gaps in the stream's frame counter (lost before they were read)
  int64_t unpaired = 0;  // frames that matched no master frame
  SkewStats skew;        // timestamp of this stream's frame - the master's, over the pairs
};

struct DeviceStats {
  std::string camera;
  std::vector<StreamKind> streams;
  std::vector<StreamStats> stream;  // per entry of `streams`
  int64_t before_start = 0;         // frames before Start() (ignored)
  int64_t settling = 0;             // master frames not at the requested setting
  int64_t steps = 0;                // steps decided (recorded or skipped)
  int64_t submitted = 0, dropped = 0, incomplete = 0;
  // Settings of the submitted steps: (exposure_ms, gain) -> count.
  std::map<std::pair<double, double>, int64_t> colour_settings, ir_settings;
};

class CaptureController {
 public:
  CaptureController(ControllerOptions options, std::vector<DeviceSetup> devices,
                    FrameSetSink* sink);

  // Arms the sequencer; frames before this are ignored. Call once the streams run.
  void Start();
  // One frame of device `device`. Thread-safe. Throws RuntimeError when a device ignores the
  // exposure settings (see max_settle_frames) or refuses one.
  void OnFrame(int device, RawFrame frame);
  // Records no further steps; frames still pair with the steps already recorded (so that the
  // last steps of a recording stopped by a signal or a time limit get their partners).
  void Close();
  // Resolves the frames still waiting for a partner (at the end of a recording).
  void Flush();
  // Every device has decided `frames` steps (never true with frames = 0).
  bool Done() const;
  // Recorded master frames still waiting for a partner frame (keep reading until 0).
  size_t Pending() const;

  std::vector<DeviceStats> stats() const;
  std::vector<StepRecord> steps() const;
  std::vector<FrameLogEntry> log(int device, StreamKind stream) const;
  const ControllerOptions& options() const { return options_; }

 private:
  struct Tagged {
    RawFrame frame;
    bool record = false;  // master: recorded as a step
    int64_t step = -1;
    ExposureSetting setting;  // the setting in force (colour for colour frames, IR otherwise)
    bool known = false;
    int64_t log_index = -1;  // its entry in the frame log
  };
  struct ScheduleEntry {
    int64_t after_timestamp_us;
    ExposureSetting setting;
    bool known;
  };
  struct Device {
    DeviceSetup setup;
    std::unique_ptr<StreamPairer<Tagged>> pairer;
    DeviceStats stats;
    std::vector<int64_t> last_frame_index;
    std::vector<ScheduleEntry> colour_schedule, ir_schedule;
    bool armed = false;      // the first setting has been applied
    int64_t step = 0;        // the step the sequencer waits for
    ExposureSetting target;  // what the master sensor should show for `step`
    bool target_known = false;
    int settle_left = 0;
    int settle_run = 0;
    bool have_origin = false;
    int64_t origin_timestamp_us = 0;  // device time of step 0
    double origin_host_s = 0;         // its arrival on the common clock
    std::vector<std::vector<FrameLogEntry>> log;
  };

  int StreamSlot(const Device& d, StreamKind kind) const;
  bool MasterIsColour(const Device& d) const;
  // The setting in force for a frame: its own read-back, else the schedule at `timestamp_us`
  // (the frame's own for a master frame; for a partner frame, its master's: a setting made
  // while handling master frame n holds from the partners of frame n + 1 on).
  void Resolve(const Device& d, const RawFrame& f, int64_t timestamp_us, ExposureSetting* setting,
               bool* known) const;
  // Applies step `step`'s settings to the device after the frame at `timestamp_us`.
  void ApplyStep(Device* d, int64_t step, int64_t timestamp_us, bool first);
  void Emit(Device* d, std::vector<StreamPairer<Tagged>::Group> groups);

  ControllerOptions options_;
  std::vector<Device> devices_;
  FrameSetSink* sink_;
  bool started_ = false;
  bool closed_ = false;
  bool have_common_origin_ = false;
  double common_origin_host_s_ = 0;
  std::vector<StepRecord> steps_;
  mutable std::mutex mutex_;
};

}  // namespace hdr3d::capture
