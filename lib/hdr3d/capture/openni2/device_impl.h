#pragma once
// What openni2_device.cc (Device) and frame_pump.cc (FramePump) share: the device's OpenNI state
// and OpenNI's last error as one line. Internal to capture/openni2/; includes OpenNI.h.

#include <OpenNI.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hdr3d/capture/oni_frame_log.h"
#include "hdr3d/capture/openni2/openni2_device.h"

namespace hdr3d::capture::openni2 {

// OpenNI's extended error of the last call, on one line ("no details from OpenNI" if none).
inline std::string Extended() {
  std::string e = openni::OpenNI::getExtendedError();
  while (!e.empty() && (e.back() == '\n' || e.back() == ' ' || e.back() == '\t')) e.pop_back();
  while (!e.empty() && (e.front() == '\n' || e.front() == ' ' || e.front() == '\t')) e.erase(0, 1);
  for (char& c : e) {
    if (c == '\n' || c == '\t') c = ' ';
  }
  return e.empty() ? "no details from OpenNI" : e;
}

struct Device::Impl {
  openni::Device device;
  DeviceInfo info;
  bool playback = false;
  struct Stream {
    StreamKind kind;
    openni::VideoStream stream;
    VideoModeInfo mode;
    openni::PixelFormat format = openni::PIXEL_FORMAT_RGB888;
  };
  std::vector<std::unique_ptr<Stream>> streams;
  openni::Recorder recorder;
  bool recording = false, started = false;
  std::optional<OniFrameLog> log;

  Stream* Find(StreamKind k) const {
    for (const auto& s : streams) {
      if (s->kind == k) return s.get();
    }
    return nullptr;
  }
  // The stream that carries the sensor of `k`: colour, or the IR sensor (depth before IR).
  Stream* SensorStream(StreamKind k) const {
    if (k == StreamKind::kColour) return Find(StreamKind::kColour);
    Stream* s = Find(StreamKind::kDepth);
    return s ? s : Find(StreamKind::kIr);
  }
  std::string Name() const {
    return info.serial.empty() ? info.uri : info.uri + " (" + info.serial + ")";
  }
};

}  // namespace hdr3d::capture::openni2
