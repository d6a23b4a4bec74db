#pragma once
// OpenNI2 stream properties private to hdr3d (above ONI_STREAM_PROPERTY_PRIVATE_BASE = 65535),
// shared by hdr3d-capture and the project's test driver (tests/capture/driver/). A driver that
// knows what it applied to each frame can implement them; hdr3d-capture uses them when a stream
// says it supports them and falls back to the standard properties otherwise (docs/capture.md).

#include <cstdint>

namespace hdr3d::capture::openni2 {

// getProperty(kPropertyFrameExposure, Hdr3dFrameExposure*): the caller sets `frame_index` (the
// OniFrame::frameIndex of a frame it has read); the driver fills in the exposure (ms) and gain
// (100 = unity) it applied to that frame and sets `found` to 1, or sets `found` to 0 when it no
// longer remembers that frame. On a depth or IR stream it is the IR sensor's setting.
constexpr int kPropertyFrameExposure = 0x1D3D0001;

struct Hdr3dFrameExposure {
  int32_t frame_index;
  int32_t exposure_ms;
  int32_t gain;
  int32_t found;
};

}  // namespace hdr3d::capture::openni2
