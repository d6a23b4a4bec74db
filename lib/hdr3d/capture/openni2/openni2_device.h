#pragma once
// OpenNI2 devices for hdr3d-capture (library hdr3d_openni2; only that tool links libOpenNI2).
// Enumerates devices, opens one by URI or serial number (or an .oni file, which OpenNI2 opens
// as a device), configures streams and manual exposure, records .oni files, and reads frames.
// OpenNI's headers stay in the .cc: this header shows hdr3d types only.
//
// Known behaviour of Debian's OpenNI2 2.2 that this code works around (docs/capture.md):
// exposure settings are ignored until a stream runs (so they are made after Start); a stream
// keeps only its newest frame (frames read late are lost; the frame counter shows the gaps,
// counted as `missed`); the recorder renumbers frames and shifts timestamps to 0 and drops the
// exposure (hence the .oni side-car, oni_frame_log.h); a played-back file delivers every frame
// only at the manual playback speed, one frame per read.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hdr3d/capture/capture_controller.h"
#include "hdr3d/capture/capture_types.h"
#include "hdr3d/capture/oni_frame_log.h"

namespace hdr3d::capture::openni2 {

struct VideoModeInfo {
  int width = 0, height = 0, fps = 0;
  std::string pixel_format;  // rgb888, depth-1mm, depth-100um, gray16, ...
};

struct SensorInfo {
  StreamKind kind = StreamKind::kColour;
  std::vector<VideoModeInfo> modes;
  // Which camera properties the sensor's stream supports.
  bool exposure = false, gain = false, auto_exposure = false, auto_white_balance = false;
  bool frame_exposure = false;  // hdr3d's per-frame exposure property (hdr3d_oni_properties.h)
  float horizontal_fov_rad = 0, vertical_fov_rad = 0;
};

struct DeviceInfo {
  std::string uri, name, vendor, serial, firmware;
  int usb_vendor_id = 0, usb_product_id = 0;
  std::vector<SensorInfo> sensors;
  bool registration_supported = false;  // hardware depth-to-colour registration
  std::string error;                    // set when the device could not be opened to read the rest
};

// OpenNI::initialize on construction, shutdown on destruction. Throws RuntimeError with OpenNI's
// extended error (e.g. "Found no files matching '.../OpenNI2/Drivers/lib*.so.0'").
class Session {
 public:
  Session();
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
  static std::string Version();
};

// Every device OpenNI reports; with `open_each`, each one is opened to read its serial number,
// sensors, modes and supported camera properties (devices in use elsewhere report an error).
std::vector<DeviceInfo> ListDevices(const Session& session, bool open_each);

struct StreamRequest {
  StreamKind kind = StreamKind::kColour;
  int width = 0, height = 0, fps = 0;  // 0 = any; unspecified modes prefer 640x480 at 30 fps
};

struct OpenRequest {
  std::string device;  // URI or serial number; "" = the first device. Playback: the .oni path
  bool playback = false;
  std::vector<StreamRequest> streams;  // playback: empty = every stream in the file
  bool hardware_registration = false;  // default off: hdr3d registers with its own calibration
  bool mirroring = false;
};

class Device : public ExposureControl {
 public:
  // Opens and configures (modes, registration, mirroring, cropping off) but does not start.
  // Throws InputError for a device or mode that does not exist, RuntimeError when OpenNI fails.
  static std::unique_ptr<Device> Open(const Session& session, const OpenRequest& request);
  ~Device() override;

  const DeviceInfo& info() const;
  bool playback() const;
  std::vector<StreamKind> streams() const;
  VideoModeInfo mode(StreamKind kind) const;
  const SensorInfo* sensor(StreamKind kind) const;
  // Depth codes: units per metre of the depth stream's pixel format (1000 for 1 mm, 10000 for
  // 100 um) and the stream's valid value range (codes).
  double depth_units_per_metre() const;
  int depth_min_value() const;
  int depth_max_value() const;
  // Playback: frames of the stream in the file; its side-car, when `<file>.yaml` exists.
  int64_t playback_frames(StreamKind kind) const;
  const OniFrameLog* frame_log() const;

  // Records every frame of every stream into `path` (lossless). Call before Start.
  void RecordOni(const std::string& path);
  void Start();
  // Turns auto exposure and auto white balance off (colour; auto exposure also on the IR
  // sensor when it has it), reading each back. Call after Start. Returns warnings (e.g. a
  // property the device does not have); throws RuntimeError when the device keeps it on.
  std::vector<std::string> DisableAuto();
  // Stops the .oni recorder (finishing the file) and the streams. Idempotent.
  void Stop();

  bool CanControl(StreamKind stream) const override;
  std::optional<ExposureSetting> Apply(StreamKind stream, const ExposureSetting& s) override;
  // The current exposure and gain of the sensor behind `stream`, as the device reports them.
  std::optional<ExposureSetting> ReadSetting(StreamKind stream) const;

  struct Impl;

 private:
  explicit Device(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  friend class FramePump;
};

// Reads the frames of every stream of several devices (OpenNI::waitForAnyStream, readFrame),
// converted to RawFrame: colour to B G R, depth and IR as 16-bit codes, the applied exposure of
// the frame where the driver reports it, and in playback the original timestamps, frame
// counters and exposures from the side-car.
class FramePump : public FrameSource {
 public:
  explicit FramePump(std::vector<Device*> devices);
  ~FramePump() override;
  // Waits up to `timeout_ms` for a frame; false on time-out. `device` indexes the devices.
  bool Next(int timeout_ms, int* device, RawFrame* frame) override;
  // Playback only: every stream has delivered every frame of its file.
  bool PlaybackFinished() const;
  bool Finished() const override { return PlaybackFinished(); }
  // Device::Stop of every device.
  void Stop() override;
  // Frames of a played-back file that the side-car did not know.
  int64_t unmatched() const { return unmatched_; }
  // Live frames without a per-frame report get the sensor's current exposure and gain as read
  // at arrival. Only right when nothing changes them during the recording (auto exposure left
  // on, no sequence): a sequencer's changes would be read before the frame they apply to.
  void ReadCurrentSettings(bool on) { read_current_ = on; }

 private:
  struct Stream;
  std::vector<Device*> devices_;
  std::vector<std::unique_ptr<Stream>> streams_;
  double start_s_;
  int64_t unmatched_ = 0;
  bool read_current_ = false;
};

}  // namespace hdr3d::capture::openni2
