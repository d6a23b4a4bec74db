#include <OpenNI.h>

#include <chrono>
#include <cstring>
#include <opencv2/imgproc.hpp>

#include "hdr3d/capture/openni2/device_impl.h"
#include "hdr3d/capture/openni2/hdr3d_oni_properties.h"
#include "hdr3d/capture/openni2/openni2_device.h"
#include "hdr3d/core/error.h"

namespace hdr3d::capture::openni2 {

// --- FramePump -------------------------------------------------------------------------------

struct FramePump::Stream {
  int device = 0;
  Device::Impl::Stream* stream = nullptr;
  bool frame_exposure = false;
  std::unique_ptr<OniFrameMatcher> matcher;  // playback with a side-car
  int64_t delivered = 0, total = 0;
};

FramePump::FramePump(std::vector<Device*> devices) : devices_(std::move(devices)) {
  start_s_ =
      std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  for (size_t d = 0; d < devices_.size(); ++d) {
    for (auto& s : devices_[d]->impl_->streams) {
      auto ps = std::make_unique<Stream>();
      ps->device = static_cast<int>(d);
      ps->stream = s.get();
      ps->frame_exposure = s->stream.isPropertySupported(kPropertyFrameExposure);
      if (devices_[d]->playback()) {
        ps->total = devices_[d]->playback_frames(s->kind);
        if (const OniFrameLog* log = devices_[d]->frame_log()) {
          if (const OniFrameLog::Stream* ls = log->Find(s->kind)) {
            ps->matcher = std::make_unique<OniFrameMatcher>(ls->frames);
          }
        }
      }
      streams_.push_back(std::move(ps));
    }
  }
}

FramePump::~FramePump() = default;

void FramePump::Stop() {
  for (Device* d : devices_) d->Stop();
}

bool FramePump::PlaybackFinished() const {
  for (const auto& s : streams_) {
    if (!devices_[s->device]->playback() || s->delivered < s->total) return false;
  }
  return !streams_.empty();
}

bool FramePump::Next(int timeout_ms, int* device, RawFrame* out) {
  std::vector<openni::VideoStream*> list;
  std::vector<Stream*> live;
  for (auto& s : streams_) {
    // A played-back stream that has delivered its last frame would make the wait time out.
    if (devices_[s->device]->playback() && s->total > 0 && s->delivered >= s->total) continue;
    list.push_back(&s->stream->stream);
    live.push_back(s.get());
  }
  if (list.empty()) return false;
  int ready = -1;
  const openni::Status rc = openni::OpenNI::waitForAnyStream(
      list.data(), static_cast<int>(list.size()), &ready, timeout_ms);
  if (rc == openni::STATUS_TIME_OUT) return false;
  if (rc != openni::STATUS_OK || ready < 0) {
    throw RuntimeError("OpenNI2", "waiting for frames failed: " + Extended());
  }
  Stream* s = live[ready];
  openni::VideoFrameRef ref;
  if (s->stream->stream.readFrame(&ref) != openni::STATUS_OK || !ref.isValid()) {
    throw RuntimeError("OpenNI2", std::string("cannot read a ") + ToString(s->stream->kind) +
                                      " frame: " + Extended());
  }
  ++s->delivered;
  const double now =
      std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  RawFrame f;
  f.stream = s->stream->kind;
  f.timestamp_us = static_cast<int64_t>(ref.getTimestamp());
  f.frame_index = ref.getFrameIndex();
  f.host_time_s = now - start_s_;
  const int w = ref.getWidth(), h = ref.getHeight();
  const size_t stride = static_cast<size_t>(ref.getStrideInBytes());
  void* data = const_cast<void*>(ref.getData());
  switch (ref.getVideoMode().getPixelFormat()) {
    case openni::PIXEL_FORMAT_RGB888:
      cv::cvtColor(cv::Mat(h, w, CV_8UC3, data, stride), f.image, cv::COLOR_RGB2BGR);
      break;
    case openni::PIXEL_FORMAT_DEPTH_1_MM:
    case openni::PIXEL_FORMAT_DEPTH_100_UM:
    case openni::PIXEL_FORMAT_GRAY16:
      f.image = cv::Mat(h, w, CV_16UC1, data, stride).clone();
      break;
    case openni::PIXEL_FORMAT_GRAY8:
      cv::Mat(h, w, CV_8UC1, data, stride).convertTo(f.image, CV_16U);
      break;
    default:
      throw RuntimeError("OpenNI2", std::string("the ") + ToString(s->stream->kind) +
                                        " stream delivered a pixel format hdr3d does not read");
  }
  if (s->frame_exposure) {
    Hdr3dFrameExposure q{static_cast<int32_t>(f.frame_index), 0, 0, 0};
    int size = sizeof(q);
    if (s->stream->stream.getProperty(kPropertyFrameExposure, &q, &size) == openni::STATUS_OK &&
        q.found) {
      f.applied = ExposureSetting{static_cast<double>(q.exposure_ms), static_cast<double>(q.gain)};
    }
  }
  if (!f.applied && read_current_ && !devices_[s->device]->playback()) {
    f.applied = devices_[s->device]->ReadSetting(s->stream->kind);
  }
  if (s->matcher) {
    const FrameLogEntry* e = s->matcher->Match(FrameHash(f.image), f.timestamp_us);
    if (e == nullptr) {
      ++unmatched_;
    } else {
      f.timestamp_us = e->timestamp_us;
      f.frame_index = e->frame_index;
      if (e->known) f.applied = e->setting;
    }
  }
  *device = s->device;
  *out = std::move(f);
  return true;
}

}  // namespace hdr3d::capture::openni2
