// libHdr3dSynth.so.0: an OpenNI2 driver that presents hdr3d-synth scenes as live RGB-D devices,
// so that hdr3d-capture can be tested end to end through the real libOpenNI2 with no camera
// (docs/capture.md, "Testing without a camera").
//
// Each camera of a rig (HDR3D_SYNTH_RIG, default: one Kinect-like VGA camera) is one device,
// URI hdr3d-synth://<index>, serial HDR3DSYNTH<index>. Its colour (RGB888), depth (1 mm) and IR
// (16-bit, 10-bit codes) streams show the scene (HDR3D_SYNTH_SCENE, default: a small built-in
// room) rendered with the project's synth code: the truth once per device (RenderTruth), then one
// SimulateCapture per frame at the exposure set on the device:
//
//   colour_k = colour exposure_ms / nominal_ms x colour gain / 100
//   ir_k     = IR exposure_ms / nominal_ms x IR gain / 100        (the depth and IR streams)
//
// with nominal_ms = HDR3D_SYNTH_NOMINAL_EXPOSURE_MS (default 16). Frame n (OniFrame::frameIndex,
// from 1) draws its noise from synth::MixSeed(HDR3D_SYNTH_SEED, camera index, n), exactly as
// hdr3d-synth would for its frame n. Settings are latched at the start of each frame: a setting
// made while frame n is delivered applies from frame n + 1. Frames come at the mode's rate on a
// real clock (HDR3D_SYNTH_FPS overrides it; "max" = as fast as they can be simulated), with
// timestamps in microseconds since the device was opened.
//
// Like real OpenNI2 2.2 devices, exposure, gain and the auto controls are ignored until the
// stream they are set on runs (setProperty succeeds, the value does not change: read it back),
// and auto exposure is on at first (the colour sensor then runs at the nominal exposure whatever
// is set). The cropping property is reported (without it OniFile playback drops every frame).
// Depth codes are millimetres (ONI_PIXEL_FORMAT_DEPTH_1_MM): the scene's depth model is replaced
// by the metric millimetre model with the same range; the colour response is forced to 8 bits.
//
// Environment: HDR3D_SYNTH_SCENE, HDR3D_SYNTH_RIG (paths; relative ones resolve against $PWD),
// HDR3D_SYNTH_DEVICES (how many rig cameras to present), HDR3D_SYNTH_FPS, HDR3D_SYNTH_SEED,
// HDR3D_SYNTH_NOMINAL_EXPOSURE_MS, HDR3D_SYNTH_SUPERSAMPLING (default 1), HDR3D_SYNTH_CACHE (N > 0:
// simulate only N noise realisations per exposure and reuse them, for rate measurements),
// HDR3D_SYNTH_DEPTH_OFFSET_US (shift depth and IR timestamps, to test pairing).

#include <Driver/OniDriverAPI.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <string>
#include <thread>
#include <vector>

#include "hdr3d/capture/openni2/hdr3d_oni_properties.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/synth/simulate.h"

namespace {

using namespace hdr3d;
using Clock = std::chrono::steady_clock;
using hdr3d::capture::openni2::Hdr3dFrameExposure;
using hdr3d::capture::openni2::kPropertyFrameExposure;

// --- configuration ---------------------------------------------------------------------------

std::string Env(const char* name, const std::string& fallback = "") {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : fallback;
}

// OpenNI changes the working directory to the drivers folder while it loads drivers: resolve
// relative paths against the shell's.
std::string EnvPath(const char* name) {
  std::string p = Env(name);
  if (!p.empty() && p[0] != '/') {
    const std::string pwd = Env("PWD");
    if (!pwd.empty()) p = pwd + "/" + p;
  }
  return p;
}

struct Config {
  std::string scene_path, rig_path;
  double fps = 0;  // 0: the mode's; < 0: as fast as possible
  uint64_t seed = 1;
  double nominal_ms = 16;
  int supersampling = 1;
  int cache = 0;
  int64_t depth_offset_us = 0;
  int devices = -1;
};

Config ReadConfig() {
  Config c;
  c.scene_path = EnvPath("HDR3D_SYNTH_SCENE");
  c.rig_path = EnvPath("HDR3D_SYNTH_RIG");
  const std::string fps = Env("HDR3D_SYNTH_FPS");
  if (fps == "max") {
    c.fps = -1;
  } else if (!fps.empty()) {
    c.fps = std::atof(fps.c_str());
  }
  c.seed = std::strtoull(Env("HDR3D_SYNTH_SEED", "1").c_str(), nullptr, 10);
  c.nominal_ms = std::atof(Env("HDR3D_SYNTH_NOMINAL_EXPOSURE_MS", "16").c_str());
  if (!(c.nominal_ms > 0)) c.nominal_ms = 16;
  c.supersampling = std::max(1, std::atoi(Env("HDR3D_SYNTH_SUPERSAMPLING", "1").c_str()));
  c.cache = std::max(0, std::atoi(Env("HDR3D_SYNTH_CACHE", "0").c_str()));
  c.depth_offset_us = std::atoll(Env("HDR3D_SYNTH_DEPTH_OFFSET_US", "0").c_str());
  if (!Env("HDR3D_SYNTH_DEVICES").empty())
    c.devices = std::atoi(Env("HDR3D_SYNTH_DEVICES").c_str());
  return c;
}

// One Kinect-like VGA camera.
Rig DefaultRig() {
  Rig rig;
  RigCamera cam;
  cam.name = "synth0";
  Intrinsics c;
  c.fx = c.fy = 525;
  c.cx = 319.5;
  c.cy = 239.5;
  c.width = 640;
  c.height = 480;
  Intrinsics d = c;
  d.fx = d.fy = 580;
  cam.colour = CameraModel(c, Distortion());
  cam.depth = CameraModel(d, Distortion());
  cam.colour_from_depth.translation = Eigen::Vector3d(-0.025, 0, 0);
  rig.cameras.push_back(cam);
  return rig;
}

// A small room: walls, a box near the camera and a bright lamp.
synth::Scene DefaultScene() {
  synth::Scene s;
  s.name = "hdr3d-synth driver room";
  synth::Material wall;
  wall.name = "wall";
  wall.albedo = {0.6, 0.58, 0.55};
  wall.ir_albedo = 0.6;
  synth::Material box;
  box.name = "box";
  box.albedo = {0.85, 0.85, 0.8};
  box.ir_albedo = 0.85;
  synth::Material lamp;
  lamp.name = "lamp";
  lamp.emission = {40, 36, 30};
  lamp.ir_emission = 8;
  s.materials = {wall, box, lamp};
  synth::Object room;
  room.shape = synth::Object::Shape::kBox;
  room.material = 0;
  room.centre = {0, 0, 2};
  room.half_size = {2.5, 1.5, 3};
  synth::Object cube;
  cube.shape = synth::Object::Shape::kBox;
  cube.material = 1;
  cube.centre = {-0.3, 0.4, 1.0};
  cube.half_size = {0.2, 0.2, 0.2};
  synth::Object bulb;
  bulb.shape = synth::Object::Shape::kSphere;
  bulb.material = 2;
  bulb.centre = {0.4, -0.4, 2.5};
  bulb.radius = 0.08;
  s.objects = {room, cube, bulb};
  synth::PointLight light;
  light.position = bulb.centre;
  light.intensity = {1.5, 1.4, 1.2};
  light.ir_intensity = 1.0;
  s.lights = {light};
  return s;
}

// What a device's sensors are set to.
struct Settings {
  bool auto_exposure = true, auto_white_balance = true;
  int colour_exposure_ms = 16, colour_gain = 100;
  int ir_exposure_ms = 16, ir_gain = 100;
};

struct Applied {
  int frame_index = -1;
  int colour_exposure_ms = 0, colour_gain = 0, ir_exposure_ms = 0, ir_gain = 0;
};

// The scene and the rig, shared by the devices and loaded when the first device opens.
struct World {
  Config config;
  Rig rig;
  synth::Scene scene;
  std::unique_ptr<synth::RigRays> rays;
  bool loaded = false;
  std::string error;
  std::mutex mutex;

  bool Load() {
    std::lock_guard<std::mutex> lock(mutex);
    if (loaded) return error.empty();
    loaded = true;
    try {
      scene = config.scene_path.empty() ? DefaultScene() : ReadSceneYaml(config.scene_path);
      const DepthModel original = scene.sensor.depth_model;
      if (!(original.encoding == DepthModel::Encoding::kMetric &&
            original.units_per_metre == 1000 && original.invalid_code == 0)) {
        DepthModel mm = DepthModel::MetricMillimetres();
        mm.r_min_m = original.r_min_m;
        mm.r_max_m = original.r_max_m;
        scene.sensor.depth_model = mm;
      }
      scene.sensor.colour_bits = 8;
      rays = std::make_unique<synth::RigRays>(rig);
    } catch (const std::exception& e) {
      error = e.what();
    }
    return error.empty();
  }
};

class SynthDevice;

// --- streams ---------------------------------------------------------------------------------

class SynthStream : public oni::driver::StreamBase {
 public:
  SynthStream(SynthDevice* device, OniSensorType type, OniVideoMode mode)
      : device_(device), type_(type), mode_(mode) {}
  ~SynthStream() override;

  OniStatus start() override;
  void stop() override;
  OniStatus setProperty(int id, const void* data, int size) override;
  OniStatus getProperty(int id, void* data, int* size) override;
  OniBool isPropertySupported(int id) override;
  int getRequiredFrameSize() override { return mode_.resolutionX * mode_.resolutionY * Bpp(); }

  int Bpp() const { return type_ == ONI_SENSOR_COLOR ? 3 : 2; }
  OniSensorType type() const { return type_; }
  const OniVideoMode& mode() const { return mode_; }
  bool running() const { return running_.load(); }
  // Called by the device's frame thread.
  void Deliver(const cv::Mat& image, int frame_index, uint64_t timestamp_us);

 private:
  SynthDevice* device_;
  OniSensorType type_;
  OniVideoMode mode_;
  std::atomic<bool> running_{false};
};

// --- device ----------------------------------------------------------------------------------

class SynthDevice : public oni::driver::DeviceBase {
 public:
  SynthDevice(World* world, int index, oni::driver::DriverServices* services)
      : world_(world), index_(index), services_(services), opened_(Clock::now()) {
    const RigCamera& cam = world_->rig.cameras[index_];
    settings_.colour_exposure_ms = settings_.ir_exposure_ms =
        static_cast<int>(std::lround(world_->config.nominal_ms));
    const int rates[] = {15, 30, 60};
    for (int fps : rates) {
      colour_modes_.push_back(
          {ONI_PIXEL_FORMAT_RGB888, cam.colour.width(), cam.colour.height(), fps});
      depth_modes_.push_back(
          {ONI_PIXEL_FORMAT_DEPTH_1_MM, cam.depth.width(), cam.depth.height(), fps});
      ir_modes_.push_back({ONI_PIXEL_FORMAT_GRAY16, cam.depth.width(), cam.depth.height(), fps});
    }
    sensors_[0] = {ONI_SENSOR_COLOR, static_cast<int>(colour_modes_.size()), colour_modes_.data()};
    sensors_[1] = {ONI_SENSOR_DEPTH, static_cast<int>(depth_modes_.size()), depth_modes_.data()};
    sensors_[2] = {ONI_SENSOR_IR, static_cast<int>(ir_modes_.size()), ir_modes_.data()};
    serial_ = "HDR3DSYNTH" + std::to_string(index_);
  }

  ~SynthDevice() override { StopThread(); }

  OniStatus getSensorInfoList(OniSensorInfo** infos, int* count) override {
    *infos = sensors_;
    *count = 3;
    return ONI_STATUS_OK;
  }

  oni::driver::StreamBase* createStream(OniSensorType type) override {
    const OniVideoMode* mode = nullptr;
    if (type == ONI_SENSOR_COLOR) mode = &colour_modes_[1];
    if (type == ONI_SENSOR_DEPTH) mode = &depth_modes_[1];
    if (type == ONI_SENSOR_IR) mode = &ir_modes_[1];
    if (mode == nullptr) return nullptr;
    return new SynthStream(this, type, *mode);
  }

  void destroyStream(oni::driver::StreamBase* stream) override {
    stream->stop();
    delete stream;
  }

  OniStatus getProperty(int id, void* data, int* size) override {
    switch (id) {
      case ONI_DEVICE_PROPERTY_SERIAL_NUMBER:
        return CopyString(serial_, data, size);
      case ONI_DEVICE_PROPERTY_FIRMWARE_VERSION:
        return CopyString("hdr3d-synth 1", data, size);
      case ONI_DEVICE_PROPERTY_HARDWARE_VERSION:
        return CopyValue<int>(1, data, size);
      case ONI_DEVICE_PROPERTY_DRIVER_VERSION: {
        OniVersion v{2, 2, 0, 1};
        return CopyValue(v, data, size);
      }
      case ONI_DEVICE_PROPERTY_IMAGE_REGISTRATION:
        return CopyValue<int>(ONI_IMAGE_REGISTRATION_OFF, data, size);
      default:
        return ONI_STATUS_NOT_SUPPORTED;
    }
  }

  OniStatus setProperty(int id, const void* data, int size) override {
    if (id == ONI_DEVICE_PROPERTY_IMAGE_REGISTRATION && size == sizeof(int)) {
      return *static_cast<const int*>(data) == ONI_IMAGE_REGISTRATION_OFF
                 ? ONI_STATUS_OK
                 : ONI_STATUS_NOT_SUPPORTED;
    }
    return ONI_STATUS_NOT_SUPPORTED;
  }

  OniBool isPropertySupported(int id) override {
    return id == ONI_DEVICE_PROPERTY_SERIAL_NUMBER || id == ONI_DEVICE_PROPERTY_FIRMWARE_VERSION ||
           id == ONI_DEVICE_PROPERTY_HARDWARE_VERSION || id == ONI_DEVICE_PROPERTY_DRIVER_VERSION ||
           id == ONI_DEVICE_PROPERTY_IMAGE_REGISTRATION;
  }

  template <typename T>
  static OniStatus CopyValue(const T& v, void* data, int* size) {
    if (*size < static_cast<int>(sizeof(T))) return ONI_STATUS_BAD_PARAMETER;
    std::memcpy(data, &v, sizeof(T));
    *size = sizeof(T);
    return ONI_STATUS_OK;
  }
  static OniStatus CopyString(const std::string& s, void* data, int* size) {
    if (*size < static_cast<int>(s.size()) + 1) return ONI_STATUS_BAD_PARAMETER;
    std::memcpy(data, s.c_str(), s.size() + 1);
    *size = static_cast<int>(s.size()) + 1;
    return ONI_STATUS_OK;
  }

  const RigCamera& camera() const { return world_->rig.cameras[index_]; }
  const World& world() const { return *world_; }
  std::mutex& settings_mutex() { return settings_mutex_; }
  Settings& settings() { return settings_; }

  Applied Lookup(int frame_index) {
    std::lock_guard<std::mutex> lock(settings_mutex_);
    const Applied& a = applied_[static_cast<size_t>(frame_index) % applied_.size()];
    return a.frame_index == frame_index ? a : Applied{};
  }

  // A stream started or stopped: run the frame thread while any stream runs.
  OniStatus StreamStarted(SynthStream* s) {
    if (!world_->Load()) {
      services_->errorLoggerAppend("hdr3d-synth: %s", world_->error.c_str());
      return ONI_STATUS_ERROR;
    }
    std::lock_guard<std::mutex> lock(streams_mutex_);
    running_streams_.push_back(s);
    if (!thread_.joinable()) {
      stop_ = false;
      thread_ = std::thread([this] { Loop(); });
    }
    return ONI_STATUS_OK;
  }

  void StreamStopped(SynthStream* s) {
    bool last = false;
    {
      // Holding the delivery lock: returns only once the frame thread is not delivering to s.
      std::lock_guard<std::mutex> lock(streams_mutex_);
      running_streams_.erase(std::remove(running_streams_.begin(), running_streams_.end(), s),
                             running_streams_.end());
      last = running_streams_.empty();
    }
    if (last) StopThread();
  }

 private:
  void StopThread() {
    {
      std::lock_guard<std::mutex> lock(wake_mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    if (thread_.joinable() && thread_.get_id() != std::this_thread::get_id()) thread_.join();
  }

  const synth::Frame& Simulate(const synth::Exposure& e, int frame_index) {
    const Config& c = world_->config;
    if (c.cache <= 0) {
      scratch_ = synth::SimulateCapture(world_->scene.sensor, truth_, e,
                                        synth::MixSeed(c.seed, index_, frame_index));
      return scratch_;
    }
    std::vector<synth::Frame>& v = cache_[{e.colour_k, e.ir_k}];
    const size_t variant = static_cast<size_t>(frame_index) % static_cast<size_t>(c.cache);
    while (v.size() <= variant) {
      v.push_back(synth::SimulateCapture(world_->scene.sensor, truth_, e,
                                         synth::MixSeed(c.seed, index_, v.size())));
    }
    return v[variant];
  }

  void Loop() {
    truth_ = synth::RenderTruth(world_->scene, world_->rig, *world_->rays, index_,
                                world_->config.supersampling);
    double fps = world_->config.fps;
    if (fps == 0) {
      std::lock_guard<std::mutex> lock(streams_mutex_);
      fps = running_streams_.empty() ? 30 : running_streams_.front()->mode().fps;
    }
    const auto period =
        fps > 0
            ? std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / fps))
            : Clock::duration::zero();
    auto next = Clock::now();
    while (true) {
      if (period > Clock::duration::zero()) {
        std::unique_lock<std::mutex> lock(wake_mutex_);
        if (wake_.wait_until(lock, next, [&] { return stop_; })) break;
        // Stay on the frame grid; after a stall (a busy machine) skip the missed slots, as a
        // camera drops frames, rather than burst to catch up.
        const auto now = Clock::now();
        do {
          next += period;
        } while (next <= now);
      } else {
        std::lock_guard<std::mutex> lock(wake_mutex_);
        if (stop_) break;
      }
      const int n = ++frame_counter_;
      synth::Exposure e;
      Applied a;
      a.frame_index = n;
      {
        std::lock_guard<std::mutex> lock(settings_mutex_);
        const double nominal = world_->config.nominal_ms;
        a.colour_exposure_ms = settings_.auto_exposure ? static_cast<int>(std::lround(nominal))
                                                       : settings_.colour_exposure_ms;
        a.colour_gain = settings_.auto_exposure ? 100 : settings_.colour_gain;
        a.ir_exposure_ms = settings_.ir_exposure_ms;
        a.ir_gain = settings_.ir_gain;
        e.colour_k = a.colour_exposure_ms / nominal * a.colour_gain / 100.0;
        e.ir_k = a.ir_exposure_ms / nominal * a.ir_gain / 100.0;
        applied_[static_cast<size_t>(n) % applied_.size()] = a;
      }
      const synth::Frame& frame = Simulate(e, n);
      const uint64_t ts = static_cast<uint64_t>(
          std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - opened_).count());
      std::lock_guard<std::mutex> lock(streams_mutex_);
      for (SynthStream* s : running_streams_) {
        if (s->type() == ONI_SENSOR_COLOR) {
          cv::cvtColor(frame.colour, rgb_, cv::COLOR_BGR2RGB);
          s->Deliver(rgb_, n, ts);
        } else {
          const uint64_t shifted =
              static_cast<uint64_t>(static_cast<int64_t>(ts) + world_->config.depth_offset_us);
          s->Deliver(s->type() == ONI_SENSOR_DEPTH ? cv::Mat(frame.depth_raw) : cv::Mat(frame.ir),
                     n, shifted);
        }
      }
    }
  }

  World* world_;
  int index_;
  oni::driver::DriverServices* services_;
  Clock::time_point opened_;
  std::string serial_;
  std::vector<OniVideoMode> colour_modes_, depth_modes_, ir_modes_;
  OniSensorInfo sensors_[3];

  std::mutex settings_mutex_;
  Settings settings_;
  std::vector<Applied> applied_ = std::vector<Applied>(512);

  std::mutex streams_mutex_;  // the running streams; held while delivering a frame
  std::vector<SynthStream*> running_streams_;
  std::mutex wake_mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread thread_;
  int frame_counter_ = 0;

  synth::CameraTruth truth_;
  synth::Frame scratch_;
  std::map<std::pair<double, double>, std::vector<synth::Frame>> cache_;
  cv::Mat rgb_;
};

SynthStream::~SynthStream() { stop(); }

OniStatus SynthStream::start() {
  if (running_.load()) return ONI_STATUS_OK;
  const OniStatus rc = device_->StreamStarted(this);
  if (rc == ONI_STATUS_OK) running_ = true;
  return rc;
}

void SynthStream::stop() {
  if (!running_.exchange(false)) return;
  device_->StreamStopped(this);
}

OniBool SynthStream::isPropertySupported(int id) {
  switch (id) {
    case ONI_STREAM_PROPERTY_VIDEO_MODE:
    case ONI_STREAM_PROPERTY_CROPPING:
    case ONI_STREAM_PROPERTY_MIRRORING:
    case ONI_STREAM_PROPERTY_HORIZONTAL_FOV:
    case ONI_STREAM_PROPERTY_VERTICAL_FOV:
    case ONI_STREAM_PROPERTY_MAX_VALUE:
    case ONI_STREAM_PROPERTY_MIN_VALUE:
    case ONI_STREAM_PROPERTY_STRIDE:
    case ONI_STREAM_PROPERTY_EXPOSURE:
    case ONI_STREAM_PROPERTY_GAIN:
    case kPropertyFrameExposure:
      return TRUE;
    case ONI_STREAM_PROPERTY_AUTO_EXPOSURE:
    case ONI_STREAM_PROPERTY_AUTO_WHITE_BALANCE:
      return type_ == ONI_SENSOR_COLOR;
    default:
      return FALSE;
  }
}

OniStatus SynthStream::getProperty(int id, void* data, int* size) {
  const RigCamera& cam = device_->camera();
  const CameraModel& model = type_ == ONI_SENSOR_COLOR ? cam.colour : cam.depth;
  switch (id) {
    case ONI_STREAM_PROPERTY_VIDEO_MODE:
      return SynthDevice::CopyValue(mode_, data, size);
    case ONI_STREAM_PROPERTY_CROPPING: {
      OniCropping c{0, 0, 0, mode_.resolutionX, mode_.resolutionY};
      return SynthDevice::CopyValue(c, data, size);
    }
    case ONI_STREAM_PROPERTY_MIRRORING:
      return SynthDevice::CopyValue<OniBool>(FALSE, data, size);
    case ONI_STREAM_PROPERTY_HORIZONTAL_FOV:
      return SynthDevice::CopyValue<float>(
          static_cast<float>(2 * std::atan(model.width() / (2 * model.intrinsics().fx))), data,
          size);
    case ONI_STREAM_PROPERTY_VERTICAL_FOV:
      return SynthDevice::CopyValue<float>(
          static_cast<float>(2 * std::atan(model.height() / (2 * model.intrinsics().fy))), data,
          size);
    case ONI_STREAM_PROPERTY_MAX_VALUE: {
      int v = type_ == ONI_SENSOR_COLOR ? 255 : 1023;
      if (type_ == ONI_SENSOR_DEPTH) {
        v = device_->world().loaded ? static_cast<int>(std::lround(
                                          device_->world().scene.sensor.depth_model.r_max_m * 1000))
                                    : 10000;
      }
      return SynthDevice::CopyValue<int>(v, data, size);
    }
    case ONI_STREAM_PROPERTY_MIN_VALUE: {
      int v = 0;
      if (type_ == ONI_SENSOR_DEPTH && device_->world().loaded) {
        v = static_cast<int>(std::lround(device_->world().scene.sensor.depth_model.r_min_m * 1000));
      }
      return SynthDevice::CopyValue<int>(v, data, size);
    }
    case ONI_STREAM_PROPERTY_STRIDE:
      return SynthDevice::CopyValue<int>(mode_.resolutionX * Bpp(), data, size);
    case ONI_STREAM_PROPERTY_AUTO_EXPOSURE:
    case ONI_STREAM_PROPERTY_AUTO_WHITE_BALANCE:
    case ONI_STREAM_PROPERTY_EXPOSURE:
    case ONI_STREAM_PROPERTY_GAIN: {
      if (!isPropertySupported(id)) return ONI_STATUS_NOT_SUPPORTED;
      std::lock_guard<std::mutex> lock(device_->settings_mutex());
      const Settings& s = device_->settings();
      const bool colour = type_ == ONI_SENSOR_COLOR;
      int v = 0;
      if (id == ONI_STREAM_PROPERTY_AUTO_EXPOSURE) v = s.auto_exposure;
      if (id == ONI_STREAM_PROPERTY_AUTO_WHITE_BALANCE) v = s.auto_white_balance;
      // With auto exposure on, the colour sensor reports what it runs at: the nominal exposure.
      if (id == ONI_STREAM_PROPERTY_EXPOSURE) {
        v = colour ? (s.auto_exposure
                          ? static_cast<int>(std::lround(device_->world().config.nominal_ms))
                          : s.colour_exposure_ms)
                   : s.ir_exposure_ms;
      }
      if (id == ONI_STREAM_PROPERTY_GAIN) {
        v = colour ? (s.auto_exposure ? 100 : s.colour_gain) : s.ir_gain;
      }
      return SynthDevice::CopyValue<int>(v, data, size);
    }
    case kPropertyFrameExposure: {
      if (*size != static_cast<int>(sizeof(Hdr3dFrameExposure))) return ONI_STATUS_BAD_PARAMETER;
      Hdr3dFrameExposure* q = static_cast<Hdr3dFrameExposure*>(data);
      const Applied a = device_->Lookup(q->frame_index);
      q->found = a.frame_index == q->frame_index ? 1 : 0;
      const bool colour = type_ == ONI_SENSOR_COLOR;
      q->exposure_ms = colour ? a.colour_exposure_ms : a.ir_exposure_ms;
      q->gain = colour ? a.colour_gain : a.ir_gain;
      return ONI_STATUS_OK;
    }
    default:
      return ONI_STATUS_NOT_SUPPORTED;
  }
}

OniStatus SynthStream::setProperty(int id, const void* data, int size) {
  switch (id) {
    case ONI_STREAM_PROPERTY_VIDEO_MODE: {
      if (size != sizeof(OniVideoMode)) return ONI_STATUS_BAD_PARAMETER;
      if (running_.load()) return ONI_STATUS_OUT_OF_FLOW;
      OniSensorInfo* infos = nullptr;
      int count = 0;
      device_->getSensorInfoList(&infos, &count);
      const OniVideoMode& want = *static_cast<const OniVideoMode*>(data);
      for (int i = 0; i < count; ++i) {
        if (infos[i].sensorType != type_) continue;
        for (int m = 0; m < infos[i].numSupportedVideoModes; ++m) {
          const OniVideoMode& have = infos[i].pSupportedVideoModes[m];
          if (have.pixelFormat == want.pixelFormat && have.resolutionX == want.resolutionX &&
              have.resolutionY == want.resolutionY && have.fps == want.fps) {
            mode_ = want;
            return ONI_STATUS_OK;
          }
        }
      }
      return ONI_STATUS_NOT_SUPPORTED;
    }
    case ONI_STREAM_PROPERTY_CROPPING:
      if (size != sizeof(OniCropping)) return ONI_STATUS_BAD_PARAMETER;
      return static_cast<const OniCropping*>(data)->enabled ? ONI_STATUS_NOT_SUPPORTED
                                                            : ONI_STATUS_OK;
    case ONI_STREAM_PROPERTY_MIRRORING:
      if (size != sizeof(OniBool)) return ONI_STATUS_BAD_PARAMETER;
      return *static_cast<const OniBool*>(data) ? ONI_STATUS_NOT_SUPPORTED : ONI_STATUS_OK;
    case ONI_STREAM_PROPERTY_AUTO_EXPOSURE:
    case ONI_STREAM_PROPERTY_AUTO_WHITE_BALANCE:
    case ONI_STREAM_PROPERTY_EXPOSURE:
    case ONI_STREAM_PROPERTY_GAIN: {
      if (!isPropertySupported(id)) return ONI_STATUS_NOT_SUPPORTED;
      if (size != sizeof(int)) return ONI_STATUS_BAD_PARAMETER;
      const int v = *static_cast<const int*>(data);
      // Like the real devices: ignored (but accepted) until the stream runs.
      if (!running_.load()) return ONI_STATUS_OK;
      if ((id == ONI_STREAM_PROPERTY_EXPOSURE && (v < 1 || v > 1000)) ||
          (id == ONI_STREAM_PROPERTY_GAIN && (v < 1 || v > 1600))) {
        return ONI_STATUS_BAD_PARAMETER;
      }
      std::lock_guard<std::mutex> lock(device_->settings_mutex());
      Settings& s = device_->settings();
      const bool colour = type_ == ONI_SENSOR_COLOR;
      if (id == ONI_STREAM_PROPERTY_AUTO_EXPOSURE) s.auto_exposure = v != 0;
      if (id == ONI_STREAM_PROPERTY_AUTO_WHITE_BALANCE) s.auto_white_balance = v != 0;
      if (id == ONI_STREAM_PROPERTY_EXPOSURE)
        (colour ? s.colour_exposure_ms : s.ir_exposure_ms) = v;
      if (id == ONI_STREAM_PROPERTY_GAIN) (colour ? s.colour_gain : s.ir_gain) = v;
      return ONI_STATUS_OK;
    }
    default:
      return ONI_STATUS_NOT_SUPPORTED;
  }
}

void SynthStream::Deliver(const cv::Mat& image, int frame_index, uint64_t timestamp_us) {
  OniFrame* f = getServices().acquireFrame();
  if (f == nullptr) return;
  const int w = mode_.resolutionX, h = mode_.resolutionY;
  const size_t row = static_cast<size_t>(w) * Bpp();
  f->frameIndex = frame_index;
  f->timestamp = timestamp_us;
  f->sensorType = type_;
  f->videoMode = mode_;
  f->width = w;
  f->height = h;
  f->stride = static_cast<int>(row);
  f->croppingEnabled = FALSE;
  f->cropOriginX = f->cropOriginY = 0;
  f->dataSize = static_cast<int>(row * h);
  for (int y = 0; y < h && y < image.rows; ++y) {
    std::memcpy(static_cast<uint8_t*>(f->data) + y * row, image.ptr(y),
                std::min(row, static_cast<size_t>(image.cols) * image.elemSize()));
  }
  raiseNewFrame(f);
  getServices().releaseFrame(f);
}

// --- driver ----------------------------------------------------------------------------------

class SynthDriver : public oni::driver::DriverBase {
 public:
  explicit SynthDriver(OniDriverServices* services) : DriverBase(services) {}

  OniStatus initialize(oni::driver::DeviceConnectedCallback connected,
                       oni::driver::DeviceDisconnectedCallback disconnected,
                       oni::driver::DeviceStateChangedCallback state, void* cookie) override {
    DriverBase::initialize(connected, disconnected, state, cookie);
    world_.config = ReadConfig();
    try {
      world_.rig =
          world_.config.rig_path.empty() ? DefaultRig() : ReadRigYaml(world_.config.rig_path);
    } catch (const std::exception& e) {
      getServices().errorLoggerAppend("hdr3d-synth: %s", e.what());
      return ONI_STATUS_ERROR;
    }
    int n = static_cast<int>(world_.rig.cameras.size());
    if (world_.config.devices >= 0) n = std::min(n, world_.config.devices);
    for (int i = 0; i < n; ++i) {
      OniDeviceInfo info{};
      std::snprintf(info.uri, sizeof(info.uri), "hdr3d-synth://%d", i);
      std::snprintf(info.vendor, sizeof(info.vendor), "hdr3d");
      std::snprintf(info.name, sizeof(info.name), "synth %s", world_.rig.cameras[i].name.c_str());
      info.usbVendorId = 0;
      info.usbProductId = static_cast<uint16_t>(i);
      infos_.push_back(info);
    }
    for (OniDeviceInfo& info : infos_) deviceConnected(&info);
    return ONI_STATUS_OK;
  }

  oni::driver::DeviceBase* deviceOpen(const char* uri, const char* /*mode*/) override {
    for (size_t i = 0; i < infos_.size(); ++i) {
      if (std::strcmp(infos_[i].uri, uri) == 0) {
        // The scene is needed before the streams start (the depth range, the recorder's codec).
        if (!world_.Load()) {
          getServices().errorLoggerAppend("hdr3d-synth: %s", world_.error.c_str());
          return nullptr;
        }
        return new SynthDevice(&world_, static_cast<int>(i), &getServices());
      }
    }
    getServices().errorLoggerAppend("hdr3d-synth: no device '%s'", uri);
    return nullptr;
  }

  void deviceClose(oni::driver::DeviceBase* device) override { delete device; }

  OniStatus tryDevice(const char* uri) override {
    for (const OniDeviceInfo& info : infos_) {
      if (std::strcmp(info.uri, uri) == 0) return ONI_STATUS_OK;
    }
    return ONI_STATUS_ERROR;
  }

  void shutdown() override {}

 private:
  World world_;
  std::vector<OniDeviceInfo> infos_;
};

oni::driver::DriverBase* g_driver = nullptr;

}  // namespace

// The C entry points OpenNI2 looks up in a driver (OniDriverAPI.h's ONI_EXPORT_DRIVER, written
// out here because that macro needs XnLib headers Debian does not ship).
ONI_C_API_EXPORT void oniDriverCreate(OniDriverServices* services) {
  g_driver = new SynthDriver(services);
}
ONI_C_API_EXPORT void oniDriverDestroy() {
  if (g_driver) g_driver->shutdown();
  delete g_driver;
  g_driver = nullptr;
}
ONI_C_API_EXPORT OniStatus oniDriverInitialize(oni::driver::DeviceConnectedCallback connected,
                                               oni::driver::DeviceDisconnectedCallback disconnected,
                                               oni::driver::DeviceStateChangedCallback state,
                                               void* cookie) {
  return g_driver->initialize(connected, disconnected, state, cookie);
}
ONI_C_API_EXPORT OniStatus oniDriverTryDevice(const char* uri) { return g_driver->tryDevice(uri); }
ONI_C_API_EXPORT oni::driver::DeviceBase* oniDriverDeviceOpen(const char* uri, const char* mode) {
  return g_driver->deviceOpen(uri, mode);
}
ONI_C_API_EXPORT void oniDriverDeviceClose(oni::driver::DeviceBase* device) {
  g_driver->deviceClose(device);
}
ONI_C_API_EXPORT OniStatus oniDriverDeviceGetSensorInfoList(oni::driver::DeviceBase* device,
                                                            OniSensorInfo** infos, int* count) {
  return device->getSensorInfoList(infos, count);
}
ONI_C_API_EXPORT oni::driver::StreamBase* oniDriverDeviceCreateStream(
    oni::driver::DeviceBase* device, OniSensorType type) {
  return device->createStream(type);
}
ONI_C_API_EXPORT void oniDriverDeviceDestroyStream(oni::driver::DeviceBase* device,
                                                   oni::driver::StreamBase* stream) {
  device->destroyStream(stream);
}
ONI_C_API_EXPORT OniStatus oniDriverDeviceSetProperty(oni::driver::DeviceBase* device, int id,
                                                      const void* data, int size) {
  return device->setProperty(id, data, size);
}
ONI_C_API_EXPORT OniStatus oniDriverDeviceGetProperty(oni::driver::DeviceBase* device, int id,
                                                      void* data, int* size) {
  return device->getProperty(id, data, size);
}
ONI_C_API_EXPORT OniBool oniDriverDeviceIsPropertySupported(oni::driver::DeviceBase* device,
                                                            int id) {
  return device->isPropertySupported(id);
}
ONI_C_API_EXPORT void oniDriverDeviceSetPropertyChangedCallback(
    oni::driver::DeviceBase* device, oni::driver::PropertyChangedCallback handler, void* cookie) {
  device->setPropertyChangedCallback(handler, cookie);
}
ONI_C_API_EXPORT void oniDriverDeviceNotifyAllProperties(oni::driver::DeviceBase* device) {
  device->notifyAllProperties();
}
ONI_C_API_EXPORT OniStatus oniDriverDeviceInvoke(oni::driver::DeviceBase* device, int id,
                                                 void* data, int size) {
  return device->invoke(id, data, size);
}
ONI_C_API_EXPORT OniBool oniDriverDeviceIsCommandSupported(oni::driver::DeviceBase* device,
                                                           int id) {
  return device->isCommandSupported(id);
}
ONI_C_API_EXPORT OniStatus oniDriverDeviceTryManualTrigger(oni::driver::DeviceBase* device) {
  return device->tryManualTrigger();
}
ONI_C_API_EXPORT OniBool oniDriverDeviceIsImageRegistrationModeSupported(
    oni::driver::DeviceBase* device, OniImageRegistrationMode mode) {
  return device->isImageRegistrationModeSupported(mode);
}
ONI_C_API_EXPORT void oniDriverStreamSetServices(oni::driver::StreamBase* stream,
                                                 OniStreamServices* services) {
  stream->setServices(static_cast<oni::driver::StreamServices*>(services));
}
ONI_C_API_EXPORT OniStatus oniDriverStreamSetProperty(oni::driver::StreamBase* stream, int id,
                                                      const void* data, int size) {
  return stream->setProperty(id, data, size);
}
ONI_C_API_EXPORT OniStatus oniDriverStreamGetProperty(oni::driver::StreamBase* stream, int id,
                                                      void* data, int* size) {
  return stream->getProperty(id, data, size);
}
ONI_C_API_EXPORT OniBool oniDriverStreamIsPropertySupported(oni::driver::StreamBase* stream,
                                                            int id) {
  return stream->isPropertySupported(id);
}
ONI_C_API_EXPORT void oniDriverStreamSetPropertyChangedCallback(
    oni::driver::StreamBase* stream, oni::driver::PropertyChangedCallback handler, void* cookie) {
  stream->setPropertyChangedCallback(handler, cookie);
}
ONI_C_API_EXPORT void oniDriverStreamNotifyAllProperties(oni::driver::StreamBase* stream) {
  stream->notifyAllProperties();
}
ONI_C_API_EXPORT OniStatus oniDriverStreamInvoke(oni::driver::StreamBase* stream, int id,
                                                 void* data, int size) {
  return stream->invoke(id, data, size);
}
ONI_C_API_EXPORT OniBool oniDriverStreamIsCommandSupported(oni::driver::StreamBase* stream,
                                                           int id) {
  return stream->isCommandSupported(id);
}
ONI_C_API_EXPORT OniStatus oniDriverStreamStart(oni::driver::StreamBase* stream) {
  return stream->start();
}
ONI_C_API_EXPORT void oniDriverStreamStop(oni::driver::StreamBase* stream) { stream->stop(); }
ONI_C_API_EXPORT int oniDriverStreamGetRequiredFrameSize(oni::driver::StreamBase* stream) {
  return stream->getRequiredFrameSize();
}
ONI_C_API_EXPORT void oniDriverStreamSetNewFrameCallback(oni::driver::StreamBase* stream,
                                                         oni::driver::NewFrameCallback handler,
                                                         void* cookie) {
  stream->setNewFrameCallback(handler, cookie);
}
ONI_C_API_EXPORT OniStatus oniDriverStreamConvertDepthToColorCoordinates(
    oni::driver::StreamBase* depth, oni::driver::StreamBase* colour, int x, int y, OniDepthPixel z,
    int* colour_x, int* colour_y) {
  return depth->convertDepthToColorCoordinates(colour, x, y, z, colour_x, colour_y);
}
ONI_C_API_EXPORT void* oniDriverEnableFrameSync(oni::driver::StreamBase** streams, int count) {
  return g_driver->enableFrameSync(streams, count);
}
ONI_C_API_EXPORT void oniDriverDisableFrameSync(void* group) { g_driver->disableFrameSync(group); }
