#pragma once
// hdr3d-capture's run as one object (docs/capture.md): from its options, open the OpenNI2
// devices (or an .oni playback), choose the camera names and .oni paths, write the rig and the
// depth model of the recording, set up the writer and the controller, and record through
// RunRecording (recording_session.h), then write the .oni side-cars. Messages go to the
// caller's callback; nothing is printed here.
//
// The steps are separate so that the caller can declare inputs and outputs before anything is
// written: LiveRecording(options) checks the option texts, Open() opens the devices, Prepare()
// writes the folder's rig.yaml and depth-model.yaml, Record() records.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hdr3d/camera/rig.h"
#include "hdr3d/capture/capture_controller.h"
#include "hdr3d/capture/exposure_sequence.h"
#include "hdr3d/capture/openni2/openni2_device.h"
#include "hdr3d/capture/recording_index.h"
#include "hdr3d/capture/recording_session.h"
#include "hdr3d/capture/recording_writer.h"

namespace hdr3d::capture::openni2 {

// The options of a recording, as hdr3d-capture's flags give them (docs/tools.md).
struct RecordingOptions {
  std::string out;                   // the capture folder
  std::vector<std::string> devices;  // URIs or serial numbers; none = the first device
  std::string playback;              // an .oni file instead of live devices
  std::string streams = "colour,depth";
  std::string colour_mode, depth_mode, ir_mode;  // WIDTHxHEIGHT[@FPS], "" or "auto" = default
  std::string exposures_ms = "16,4", gains, nd_transmission = "1";
  int hold = 1, settle_frames = 0, max_settle_frames = 90;
  double nominal_exposure_ms = 16;
  bool auto_exposure = false, fixed_ir_exposure = false, hardware_registration = false;
  int64_t frames = 0;
  double duration_s = 0;
  std::string oni;               // also record an .oni per device
  std::string rig_path;          // "" = a nominal rig from the fields of view
  std::string cameras;           // camera names, comma-separated
  std::string depth_model_path;  // "" = the depth stream's metric model
  int queue = 32, writers = 2;
  double min_free_mb = 64, pair_tolerance_ms = 0, simulate_slow_disk_ms = 0;
};

// A mode option: "" or "auto" = the device's default; else WIDTHxHEIGHT or WIDTHxHEIGHT@FPS.
// Throws InputError naming `option`.
StreamRequest ParseStreamMode(StreamKind kind, const std::string& text, const std::string& option);

class LiveRecording {
 public:
  using Message = std::function<void(const std::string&)>;

  // Checks the option texts (streams, exposures, gains, ND transmissions): throws InputError.
  explicit LiveRecording(RecordingOptions options);
  ~LiveRecording();
  LiveRecording(const LiveRecording&) = delete;
  LiveRecording& operator=(const LiveRecording&) = delete;

  // Opens the devices (or the playback) and chooses the camera names (--cameras, the rig's, the
  // .oni side-car's, or camera<j>) and the .oni paths. Throws InputError for options that do not
  // fit the devices, RuntimeError when a device cannot be opened.
  void Open(const Session& session);
  // What the recording reads and writes (after Open).
  std::vector<std::string> inputs() const;
  std::vector<std::string> outputs() const;

  // Creates the output folder (InputError when it already holds a recording), writes its
  // rig.yaml (the --rig, else a nominal rig: warns) and depth-model.yaml, and sets up the writer
  // and the controller.
  void Prepare(const Message& warn);

  // Starts the streams, records until a stop rule fires and writes the .oni side-cars. Warns
  // (the device's auto-exposure controls, a side-car that cannot be written, dropped, lost and
  // unmatched frames, a final index that cannot be written); the result says whether it failed.
  SessionResult Record(const StopRequests& stop, const Message& warn);

  const RecordingOptions& options() const { return options_; }
  bool playback() const { return !options_.playback.empty(); }
  const std::vector<double>& nd_transmission() const { return nd_; }
  const std::vector<std::string>& names() const { return names_; }
  const Device& device(size_t j) const { return *devices_[j]; }
  size_t device_count() const { return devices_.size(); }
  const RecordingIndex& index() const { return index_; }  // as set up by Prepare
  int64_t pair_tolerance_us() const { return controller_options_.pair_tolerance_us; }
  const RecordingWriter& writer() const { return *writer_; }
  int64_t unmatched_playback_frames() const;  // after Record

 private:
  Rig OutputRig(const Message& warn) const;
  void WriteOniSideCars(const Message& warn) const;

  RecordingOptions options_;
  std::vector<StreamKind> stream_kinds_;
  ExposureSequence sequence_;
  std::vector<double> nd_;
  std::vector<std::unique_ptr<Device>> devices_;
  std::optional<Rig> rig_;
  std::vector<std::string> names_, oni_paths_;
  RecordingIndex index_;
  ControllerOptions controller_options_;
  std::vector<DeviceSetup> setups_;
  std::unique_ptr<RecordingWriter> writer_;
  std::unique_ptr<CaptureController> controller_;
  std::unique_ptr<FramePump> pump_;
};

}  // namespace hdr3d::capture::openni2
