#include "hdr3d/capture/openni2/openni2_device.h"

#include <OpenNI.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "hdr3d/capture/openni2/device_impl.h"
#include "hdr3d/capture/openni2/hdr3d_oni_properties.h"
#include "hdr3d/core/error.h"

namespace hdr3d::capture::openni2 {
namespace fs = std::filesystem;

namespace {

openni::SensorType ToSensor(StreamKind k) {
  switch (k) {
    case StreamKind::kColour:
      return openni::SENSOR_COLOR;
    case StreamKind::kDepth:
      return openni::SENSOR_DEPTH;
    case StreamKind::kIr:
      return openni::SENSOR_IR;
  }
  return openni::SENSOR_COLOR;
}

const char* FormatName(openni::PixelFormat f) {
  switch (f) {
    case openni::PIXEL_FORMAT_DEPTH_1_MM:
      return "depth-1mm";
    case openni::PIXEL_FORMAT_DEPTH_100_UM:
      return "depth-100um";
    case openni::PIXEL_FORMAT_SHIFT_9_2:
      return "shift-9-2";
    case openni::PIXEL_FORMAT_SHIFT_9_3:
      return "shift-9-3";
    case openni::PIXEL_FORMAT_RGB888:
      return "rgb888";
    case openni::PIXEL_FORMAT_YUV422:
      return "yuv422";
    case openni::PIXEL_FORMAT_GRAY8:
      return "gray8";
    case openni::PIXEL_FORMAT_GRAY16:
      return "gray16";
    case openni::PIXEL_FORMAT_JPEG:
      return "jpeg";
    case openni::PIXEL_FORMAT_YUYV:
      return "yuyv";
  }
  return "unknown";
}

// Pixel formats hdr3d reads, best first.
std::vector<openni::PixelFormat> Preferred(StreamKind k) {
  switch (k) {
    case StreamKind::kColour:
      return {openni::PIXEL_FORMAT_RGB888};
    case StreamKind::kDepth:
      return {openni::PIXEL_FORMAT_DEPTH_1_MM, openni::PIXEL_FORMAT_DEPTH_100_UM};
    case StreamKind::kIr:
      return {openni::PIXEL_FORMAT_GRAY16, openni::PIXEL_FORMAT_GRAY8};
  }
  return {};
}

std::string DeviceString(const openni::Device& d, int property) {
  char buf[256] = {0};
  int size = sizeof(buf);
  if (d.getProperty(property, buf, &size) != openni::STATUS_OK) return "";
  buf[sizeof(buf) - 1] = 0;
  std::string s(buf);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\n')) s.pop_back();
  return s;
}

std::vector<VideoModeInfo> Modes(const openni::SensorInfo* info) {
  std::vector<VideoModeInfo> out;
  if (info == nullptr) return out;
  const openni::Array<openni::VideoMode>& modes = info->getSupportedVideoModes();
  for (int i = 0; i < modes.getSize(); ++i) {
    out.push_back({modes[i].getResolutionX(), modes[i].getResolutionY(), modes[i].getFps(),
                   FormatName(modes[i].getPixelFormat())});
  }
  return out;
}

void FillStreamProperties(const openni::VideoStream& s, SensorInfo* info) {
  info->exposure = s.isPropertySupported(openni::STREAM_PROPERTY_EXPOSURE);
  info->gain = s.isPropertySupported(openni::STREAM_PROPERTY_GAIN);
  info->auto_exposure = s.isPropertySupported(openni::STREAM_PROPERTY_AUTO_EXPOSURE);
  info->auto_white_balance = s.isPropertySupported(openni::STREAM_PROPERTY_AUTO_WHITE_BALANCE);
  info->frame_exposure = s.isPropertySupported(kPropertyFrameExposure);
  info->horizontal_fov_rad = s.getHorizontalFieldOfView();
  info->vertical_fov_rad = s.getVerticalFieldOfView();
}

// Reads what a device is: serial, firmware, sensors, modes and camera properties.
DeviceInfo Describe(openni::Device& d, const openni::DeviceInfo& basic) {
  DeviceInfo out;
  out.uri = basic.getUri();
  out.name = basic.getName();
  out.vendor = basic.getVendor();
  out.usb_vendor_id = basic.getUsbVendorId();
  out.usb_product_id = basic.getUsbProductId();
  out.serial = DeviceString(d, openni::DEVICE_PROPERTY_SERIAL_NUMBER);
  out.firmware = DeviceString(d, openni::DEVICE_PROPERTY_FIRMWARE_VERSION);
  out.registration_supported =
      d.isImageRegistrationModeSupported(openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR);
  for (StreamKind k : {StreamKind::kColour, StreamKind::kDepth, StreamKind::kIr}) {
    if (!d.hasSensor(ToSensor(k))) continue;
    SensorInfo info;
    info.kind = k;
    info.modes = Modes(d.getSensorInfo(ToSensor(k)));
    out.sensors.push_back(info);
  }
  return out;
}

}  // namespace

// --- Session ---------------------------------------------------------------------------------

Session::Session() {
  if (openni::OpenNI::initialize() != openni::STATUS_OK) {
    const std::string e = Extended();
    openni::OpenNI::shutdown();
    throw RuntimeError("OpenNI2", "cannot initialise: " + e +
                                      " (drivers load from <folder of libOpenNI2.so.0>/OpenNI2/"
                                      "Drivers, see docs/capture.md)");
  }
}

Session::~Session() { openni::OpenNI::shutdown(); }

std::string Session::Version() {
  const openni::Version v = openni::OpenNI::getVersion();
  return std::to_string(v.major) + "." + std::to_string(v.minor) + "." +
         std::to_string(v.maintenance) + "." + std::to_string(v.build);
}

std::vector<DeviceInfo> ListDevices(const Session& /*session*/, bool open_each) {
  openni::Array<openni::DeviceInfo> list;
  openni::OpenNI::enumerateDevices(&list);
  std::vector<DeviceInfo> out;
  for (int i = 0; i < list.getSize(); ++i) {
    DeviceInfo info;
    info.uri = list[i].getUri();
    info.name = list[i].getName();
    info.vendor = list[i].getVendor();
    info.usb_vendor_id = list[i].getUsbVendorId();
    info.usb_product_id = list[i].getUsbProductId();
    if (open_each) {
      openni::Device d;
      if (d.open(list[i].getUri()) != openni::STATUS_OK) {
        info.error = "cannot open: " + Extended();
      } else {
        info = Describe(d, list[i]);
        for (SensorInfo& s : info.sensors) {
          openni::VideoStream stream;
          if (stream.create(d, ToSensor(s.kind)) == openni::STATUS_OK) {
            FillStreamProperties(stream, &s);
            stream.destroy();
          }
        }
        d.close();
      }
    }
    out.push_back(info);
  }
  return out;
}

// --- Device ----------------------------------------------------------------------------------

Device::Device(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Device::~Device() {
  try {
    Stop();
  } catch (...) {
  }
  for (auto& s : impl_->streams) s->stream.destroy();
  impl_->streams.clear();
  impl_->device.close();
}

std::unique_ptr<Device> Device::Open(const Session& session, const OpenRequest& request) {
  auto impl = std::make_unique<Impl>();
  openni::Device& d = impl->device;
  impl->playback = request.playback;
  if (request.playback) {
    if (!fs::is_regular_file(request.device)) throw InputError(request.device, "no such .oni file");
    if (d.open(request.device.c_str()) != openni::STATUS_OK) {
      throw InputError(request.device, "OpenNI cannot play this file: " + Extended());
    }
    impl->info = Describe(d, d.getDeviceInfo());
    impl->info.uri = request.device;
    openni::PlaybackControl* pc = d.getPlaybackControl();
    if (pc == nullptr) throw RuntimeError(request.device, "OpenNI opened it, but not as a file");
    // Manual speed: the player hands over one frame per read, so every frame arrives.
    pc->setSpeed(-1.0f);
    pc->setRepeatEnabled(false);
    const std::string side = OniFrameLogPath(request.device);
    if (fs::exists(side)) impl->log = ReadOniFrameLog(side);
  } else {
    std::string uri = request.device;
    openni::Array<openni::DeviceInfo> list;
    openni::OpenNI::enumerateDevices(&list);
    if (list.getSize() == 0) {
      throw InputError("--device", "OpenNI finds no device (" + Extended() + ")");
    }
    bool by_uri = uri.empty();
    for (int i = 0; i < list.getSize() && !by_uri; ++i) by_uri = uri == list[i].getUri();
    if (uri.empty()) uri = list[0].getUri();
    if (!by_uri) {
      // Not a URI: look for a device with this serial number.
      std::string found;
      for (int i = 0; i < list.getSize() && found.empty(); ++i) {
        openni::Device probe;
        if (probe.open(list[i].getUri()) != openni::STATUS_OK) continue;
        if (DeviceString(probe, openni::DEVICE_PROPERTY_SERIAL_NUMBER) == request.device) {
          found = list[i].getUri();
        }
        probe.close();
      }
      if (found.empty()) {
        throw InputError("--device", "'" + request.device +
                                         "' is neither the URI nor the serial number of a device "
                                         "(see hdr3d-capture --list)");
      }
      uri = found;
    }
    if (d.open(uri.c_str()) != openni::STATUS_OK) {
      throw RuntimeError(uri, "cannot open the device: " + Extended());
    }
    openni::DeviceInfo basic = d.getDeviceInfo();
    impl->info = Describe(d, basic);
  }
  (void)session;

  // Streams.
  std::vector<StreamRequest> wanted = request.streams;
  if (wanted.empty()) {
    for (const SensorInfo& s : impl->info.sensors) wanted.push_back({s.kind, 0, 0, 0});
  }
  for (const StreamRequest& want : wanted) {
    if (!d.hasSensor(ToSensor(want.kind))) {
      throw InputError("--streams", impl->info.uri + " has no " + ToString(want.kind) + " sensor");
    }
    auto s = std::make_unique<Impl::Stream>();
    s->kind = want.kind;
    if (s->stream.create(d, ToSensor(want.kind)) != openni::STATUS_OK) {
      throw RuntimeError(impl->info.uri, std::string("cannot create the ") + ToString(want.kind) +
                                             " stream: " + Extended());
    }
    if (!request.playback) {
      // Choose the mode: the preferred pixel format, the requested size and rate, else
      // 640x480 at 30 fps, else the first mode in that format.
      const openni::Array<openni::VideoMode>& modes =
          s->stream.getSensorInfo().getSupportedVideoModes();
      int best = -1, best_score = -1;
      const std::vector<openni::PixelFormat> formats = Preferred(want.kind);
      for (int i = 0; i < modes.getSize(); ++i) {
        const openni::VideoMode& m = modes[i];
        int format_rank = -1;
        for (size_t f = 0; f < formats.size(); ++f) {
          if (m.getPixelFormat() == formats[f]) format_rank = static_cast<int>(f);
        }
        if (format_rank < 0) continue;
        if ((want.width && m.getResolutionX() != want.width) ||
            (want.height && m.getResolutionY() != want.height) ||
            (want.fps && m.getFps() != want.fps)) {
          continue;
        }
        int score = 100 - 10 * format_rank;
        if (!want.width && m.getResolutionX() == 640 && m.getResolutionY() == 480) score += 4;
        if (!want.fps && m.getFps() == 30) score += 2;
        if (score > best_score) {
          best_score = score;
          best = i;
        }
      }
      if (best < 0) {
        std::string have;
        for (const VideoModeInfo& m : Modes(&s->stream.getSensorInfo())) {
          have += " " + std::to_string(m.width) + "x" + std::to_string(m.height) + "@" +
                  std::to_string(m.fps) + "/" + m.pixel_format;
        }
        throw InputError(std::string("--") + ToString(want.kind) + "-mode",
                         impl->info.uri + " has no such " + ToString(want.kind) +
                             " mode in a format hdr3d reads; it has:" + have);
      }
      if (s->stream.setVideoMode(modes[best]) != openni::STATUS_OK) {
        throw RuntimeError(impl->info.uri, std::string("cannot set the ") + ToString(want.kind) +
                                               " mode: " + Extended());
      }
      if (s->stream.isPropertySupported(openni::STREAM_PROPERTY_MIRRORING)) {
        s->stream.setMirroringEnabled(request.mirroring);
      }
      if (s->stream.isPropertySupported(openni::STREAM_PROPERTY_CROPPING)) {
        s->stream.resetCropping();
      }
    }
    const openni::VideoMode m = s->stream.getVideoMode();
    s->format = m.getPixelFormat();
    s->mode = {m.getResolutionX(), m.getResolutionY(), m.getFps(), FormatName(s->format)};
    bool readable = false;
    for (openni::PixelFormat f : Preferred(want.kind)) readable = readable || f == s->format;
    if (!readable) {
      throw InputError(impl->info.uri, std::string("the ") + ToString(want.kind) +
                                           " stream is in pixel format " + s->mode.pixel_format +
                                           ", which hdr3d does not read");
    }
    for (SensorInfo& info : impl->info.sensors) {
      if (info.kind == want.kind) FillStreamProperties(s->stream, &info);
    }
    impl->streams.push_back(std::move(s));
  }

  if (!request.playback) {
    const openni::ImageRegistrationMode mode = request.hardware_registration
                                                   ? openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR
                                                   : openni::IMAGE_REGISTRATION_OFF;
    if (d.isImageRegistrationModeSupported(mode)) {
      if (d.setImageRegistrationMode(mode) != openni::STATUS_OK && request.hardware_registration) {
        throw RuntimeError(impl->info.uri, "cannot turn hardware registration on: " + Extended());
      }
    } else if (request.hardware_registration) {
      throw InputError("--hardware-registration",
                       impl->info.uri + " has no depth-to-colour registration");
    }
  }
  return std::unique_ptr<Device>(new Device(std::move(impl)));
}

const DeviceInfo& Device::info() const { return impl_->info; }
bool Device::playback() const { return impl_->playback; }

std::vector<StreamKind> Device::streams() const {
  std::vector<StreamKind> out;
  for (const auto& s : impl_->streams) out.push_back(s->kind);
  return out;
}

VideoModeInfo Device::mode(StreamKind kind) const {
  const Impl::Stream* s = impl_->Find(kind);
  return s ? s->mode : VideoModeInfo{};
}

const SensorInfo* Device::sensor(StreamKind kind) const {
  for (const SensorInfo& s : impl_->info.sensors) {
    if (s.kind == kind) return &s;
  }
  return nullptr;
}

double Device::depth_units_per_metre() const {
  const Impl::Stream* s = impl_->Find(StreamKind::kDepth);
  if (s && s->format == openni::PIXEL_FORMAT_DEPTH_100_UM) return 10000;
  return 1000;
}

int Device::depth_min_value() const {
  const Impl::Stream* s = impl_->Find(StreamKind::kDepth);
  return s ? s->stream.getMinPixelValue() : 0;
}

int Device::depth_max_value() const {
  const Impl::Stream* s = impl_->Find(StreamKind::kDepth);
  return s ? s->stream.getMaxPixelValue() : 0;
}

int64_t Device::playback_frames(StreamKind kind) const {
  const Impl::Stream* s = impl_->Find(kind);
  if (!impl_->playback || s == nullptr) return 0;
  openni::PlaybackControl* pc = impl_->device.getPlaybackControl();
  return pc ? pc->getNumberOfFrames(s->stream) : 0;
}

const OniFrameLog* Device::frame_log() const { return impl_->log ? &*impl_->log : nullptr; }

void Device::RecordOni(const std::string& path) {
  if (impl_->started) throw RuntimeError(path, "an .oni recording must start before the streams");
  if (impl_->recorder.create(path.c_str()) != openni::STATUS_OK) {
    throw RuntimeError(path, "cannot create the .oni file: " + Extended());
  }
  for (auto& s : impl_->streams) {
    if (impl_->recorder.attach(s->stream, false) != openni::STATUS_OK) {
      throw RuntimeError(
          path, std::string("cannot record the ") + ToString(s->kind) + " stream: " + Extended());
    }
  }
  if (impl_->recorder.start() != openni::STATUS_OK) {
    throw RuntimeError(path, "cannot start recording: " + Extended());
  }
  impl_->recording = true;
}

void Device::Start() {
  for (auto& s : impl_->streams) {
    if (s->stream.start() != openni::STATUS_OK) {
      throw RuntimeError(impl_->Name(), std::string("cannot start the ") + ToString(s->kind) +
                                            " stream: " + Extended());
    }
  }
  impl_->started = true;
}

std::vector<std::string> Device::DisableAuto() {
  std::vector<std::string> warnings;
  auto off = [&](Impl::Stream* s, int property, const char* what) {
    if (s == nullptr) return;
    if (!s->stream.isPropertySupported(property)) {
      warnings.push_back(impl_->Name() + ": the " + ToString(s->kind) + " stream has no " + what +
                         " control");
      return;
    }
    // Set as OniBool (int), read back: a device that keeps it on would defeat the sequence.
    const int value = 0;
    if (s->stream.setProperty(property, &value, sizeof(value)) != openni::STATUS_OK) {
      throw RuntimeError(impl_->Name(), std::string("cannot turn ") + what + " off: " + Extended());
    }
    int back = 1;
    int size = sizeof(back);
    if (s->stream.getProperty(property, &back, &size) == openni::STATUS_OK && back != 0) {
      throw RuntimeError(impl_->Name(), std::string(what) + " stays on after turning it off");
    }
  };
  Impl::Stream* colour = impl_->Find(StreamKind::kColour);
  off(colour, openni::STREAM_PROPERTY_AUTO_EXPOSURE, "auto exposure");
  off(colour, openni::STREAM_PROPERTY_AUTO_WHITE_BALANCE, "auto white balance");
  Impl::Stream* ir = impl_->SensorStream(StreamKind::kDepth);
  if (ir && ir->stream.isPropertySupported(openni::STREAM_PROPERTY_AUTO_EXPOSURE)) {
    off(ir, openni::STREAM_PROPERTY_AUTO_EXPOSURE, "IR auto exposure");
  }
  return warnings;
}

void Device::Stop() {
  if (impl_->recording) {
    impl_->recorder.stop();
    impl_->recorder.destroy();  // waits for the recorder thread to finish the file
    impl_->recording = false;
  }
  if (impl_->started) {
    for (auto& s : impl_->streams) s->stream.stop();
    impl_->started = false;
  }
}

bool Device::CanControl(StreamKind stream) const {
  if (impl_->playback) return false;
  const Impl::Stream* s = impl_->SensorStream(stream);
  return s && s->stream.isPropertySupported(openni::STREAM_PROPERTY_EXPOSURE);
}

std::optional<ExposureSetting> Device::ReadSetting(StreamKind stream) const {
  const Impl::Stream* s = impl_->SensorStream(stream);
  if (s == nullptr) return std::nullopt;
  int exposure = 0, gain = 100;
  int size = sizeof(exposure);
  if (s->stream.getProperty(openni::STREAM_PROPERTY_EXPOSURE, &exposure, &size) !=
      openni::STATUS_OK) {
    return std::nullopt;
  }
  if (s->stream.isPropertySupported(openni::STREAM_PROPERTY_GAIN)) {
    size = sizeof(gain);
    if (s->stream.getProperty(openni::STREAM_PROPERTY_GAIN, &gain, &size) != openni::STATUS_OK) {
      gain = 100;
    }
  }
  return ExposureSetting{static_cast<double>(exposure), static_cast<double>(gain)};
}

std::optional<ExposureSetting> Device::Apply(StreamKind stream, const ExposureSetting& want) {
  Impl::Stream* s = impl_->SensorStream(stream);
  if (s == nullptr) throw RuntimeError(impl_->Name(), "no such stream to set the exposure of");
  // OpenNI's exposure and gain are integers (ms, hundredths).
  const int exposure = static_cast<int>(std::lround(want.exposure_ms));
  const int gain = static_cast<int>(std::lround(want.gain));
  if (s->stream.setProperty(openni::STREAM_PROPERTY_EXPOSURE, &exposure, sizeof(exposure)) !=
      openni::STATUS_OK) {
    throw RuntimeError(impl_->Name(), "refuses exposure " + std::to_string(exposure) +
                                          " ms on the " + ToString(s->kind) +
                                          " stream: " + Extended());
  }
  if (s->stream.isPropertySupported(openni::STREAM_PROPERTY_GAIN)) {
    if (s->stream.setProperty(openni::STREAM_PROPERTY_GAIN, &gain, sizeof(gain)) !=
        openni::STATUS_OK) {
      throw RuntimeError(impl_->Name(), "refuses gain " + std::to_string(gain) + " on the " +
                                            ToString(s->kind) + " stream: " + Extended());
    }
  } else if (gain != 100) {
    throw InputError("--gains", impl_->Name() + " has no gain control");
  }
  return ReadSetting(stream);
}

}  // namespace hdr3d::capture::openni2
