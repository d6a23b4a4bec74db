// The recording loop of hdr3d-capture without a device (recording_session.h): every stop rule,
// the drain after a stop, and the statistics of the report, driven by an in-memory frame source
// into the real controller and recording writer.

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/core.hpp>
#include <thread>

#include "hdr3d/capture/capture_controller.h"
#include "hdr3d/capture/recording_session.h"
#include "hdr3d/capture/recording_writer.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/capture_layout.h"
#include "hdr3d/io/frame_io.h"
#include "test_util.h"

namespace hdr3d::capture {
namespace {

namespace fs = std::filesystem;

// `devices` devices of a colour and a depth stream at 30 fps, depth 1 ms after colour; device d's
// clock (and its frames' arrival) `offset_us` x d later. Step s of every device comes before step
// s + 1 of any. After `limit` steps (-1 = never) it delivers nothing (time-outs); after
// `throw_after` frames it throws like an unplugged device.
class FakeSource : public FrameSource {
 public:
  FakeSource(int devices, int64_t limit, int64_t offset_us = 0)
      : devices_(devices), limit_(limit), offset_us_(offset_us) {}

  bool Next(int timeout_ms, int* device, RawFrame* frame) override {
    if (throw_after >= 0 && delivered_ >= throw_after) {
      throw RuntimeError("fake://0", "device unplugged");
    }
    if (limit_ >= 0 && step_ >= limit_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(std::min(timeout_ms, 5)));
      return false;
    }
    const int d = slot_ / 2;
    const bool depth = slot_ % 2 == 1;
    *device = d;
    frame->stream = depth ? StreamKind::kDepth : StreamKind::kColour;
    frame->frame_index = step_;
    frame->timestamp_us = step_ * 33333 + d * offset_us_ + (depth ? 1000 : 0);
    frame->host_time_s = frame->timestamp_us * 1e-6;
    frame->image = depth ? cv::Mat(4, 4, CV_16UC1, cv::Scalar(1000 + step_))
                         : cv::Mat(4, 4, CV_8UC3, cv::Scalar(10, 20, 30));
    if (++slot_ == 2 * devices_) {
      slot_ = 0;
      ++step_;
    }
    ++delivered_;
    return true;
  }
  bool Finished() const override { return playback && limit_ >= 0 && step_ >= limit_; }
  void Stop() override { ++stops; }

  int64_t delivered() const { return delivered_; }
  bool playback = false;
  int64_t throw_after = -1;
  int stops = 0;

 private:
  int devices_;
  int64_t limit_, offset_us_;
  int64_t step_ = 0, delivered_ = 0;
  int slot_ = 0;
};

// A controller of passive devices (every master frame is a step) and a writer into `out`.
struct Rec {
  Rec(const std::string& out, int devices, int64_t frames) {
    ControllerOptions co;
    co.frames = frames;
    co.pair_tolerance_us = 16667;
    std::vector<DeviceSetup> setups;
    RecordingIndex index;
    for (int d = 0; d < devices; ++d) {
      DeviceSetup s;
      s.camera = "cam" + std::to_string(d);
      s.streams = {StreamKind::kColour, StreamKind::kDepth};
      setups.push_back(s);
      RecordingCameraIndex c;
      c.name = s.camera;
      c.streams = {"colour", "depth"};
      index.cameras.push_back(c);
    }
    WriterOptions wo;
    wo.out = out;
    wo.threads = 1;
    writer = std::make_unique<RecordingWriter>(wo, index);
    controller = std::make_unique<CaptureController>(co, setups, writer.get());
  }
  SessionResult Run(FrameSource* source, SessionOptions o, StopRequests stop = {}) {
    o.live_silence_s = std::min(o.live_silence_s, 0.3);
    o.playback_silence_s = std::min(o.playback_silence_s, 0.3);
    return RunRecording(o, source, controller.get(), writer.get(), stop,
                        std::chrono::steady_clock::now());
  }
  std::unique_ptr<RecordingWriter> writer;
  std::unique_ptr<CaptureController> controller;
};

TEST(CaptureSession, StopsAfterFramesWithEveryStepWrittenAndCounted) {
  test::ScratchDir dir;
  Rec rec(dir / "out", 2, 5);
  FakeSource source(2, -1, 2000);
  const SessionResult r = rec.Run(&source, {});
  EXPECT_EQ(r.stop_reason, "frames");
  EXPECT_EQ(r.index.stop_reason, "frames");
  EXPECT_TRUE(r.index.complete);
  EXPECT_FALSE(r.failed());
  EXPECT_FALSE(r.abandoned);
  EXPECT_EQ(source.stops, 1);
  ASSERT_EQ(r.cameras.size(), 2u);
  EXPECT_EQ(r.written, 10);
  EXPECT_EQ(r.dropped, 0);
  EXPECT_EQ(r.missed, 0);
  EXPECT_EQ(r.writer.written, 10);
  for (int d = 0; d < 2; ++d) {
    EXPECT_EQ(r.index.cameras[d].written, 5) << d;
    EXPECT_EQ(r.stats[d].steps, 5) << d;
    ASSERT_TRUE(r.cameras[d].fps_recorded.has_value()) << d;
    EXPECT_NEAR(*r.cameras[d].fps_recorded, 1e6 / 33333, 1e-9) << d;
    EXPECT_EQ(r.cameras[d].written_times_us.size(), 5u) << d;
    const std::string cam = dir / ("out/cam" + std::to_string(d));
    EXPECT_EQ(ScanCameraFrames(cam).size(), 5u) << d;
    for (const char* suffix : {kFrameYamlSuffix, kColourSuffix, kDepthSuffix}) {
      EXPECT_TRUE(fs::exists(cam + "/" + FrameStem(4) + suffix)) << suffix;
    }
  }
  EXPECT_EQ(r.steps.size(), 10u);
  // Camera 1 runs 2 ms behind camera 0: every written step pairs, 2 ms apart.
  ASSERT_EQ(r.device_skew.size(), 1u);
  EXPECT_EQ(r.device_skew[0].count, 5);
  EXPECT_NEAR(r.device_skew[0].mean_abs_us(), 2000, 1);
  EXPECT_LE(r.recorded_s, r.total_s);
}

TEST(CaptureSession, StopRequestNamesTheSignalAndKeepsWhatWasRecorded) {
  test::ScratchDir dir;
  Rec rec(dir / "out", 1, 0);  // until stopped
  FakeSource source(1, -1);
  StopRequests stop;
  stop.count = [&] { return source.delivered() >= 14 ? 1 : 0; };
  stop.reason = [] { return std::string("SIGTERM"); };
  const SessionResult r = rec.Run(&source, {}, stop);
  EXPECT_EQ(r.stop_reason, "SIGTERM");
  EXPECT_EQ(r.index.stop_reason, "SIGTERM");
  EXPECT_TRUE(r.index.complete);
  EXPECT_FALSE(r.abandoned);  // no second request while draining
  EXPECT_EQ(r.written, 7);    // 14 frames = 7 colour + depth steps, all paired
  EXPECT_EQ(ScanCameraFrames(dir / "out/cam0").size(), 7u);
}

TEST(CaptureSession, DurationAndSilentLiveDevice) {
  test::ScratchDir dir;
  {
    Rec rec(dir / "a", 1, 0);
    FakeSource source(1, -1);
    SessionOptions o;
    o.duration_s = 0.2;
    const SessionResult r = rec.Run(&source, o);
    EXPECT_EQ(r.stop_reason, "duration");
    EXPECT_GE(r.recorded_s, 0.2);
    EXPECT_GT(r.written, 0);
    EXPECT_FALSE(r.failed());
  }
  {
    Rec rec(dir / "b", 1, 0);
    FakeSource source(1, 3);  // three steps, then silence
    const SessionResult r = rec.Run(&source, {});
    EXPECT_EQ(r.stop_reason, "error");
    EXPECT_EQ(r.device_error, "no frames from the device for 10 s");
    EXPECT_TRUE(r.failed());
    EXPECT_EQ(r.written, 3);  // what came before is complete
    EXPECT_EQ(r.index.stop_reason, "error");
  }
}

TEST(CaptureSession, PlaybackEndsAtTheEndOfTheFile) {
  test::ScratchDir dir;
  Rec rec(dir / "out", 1, 0);
  FakeSource source(1, 4);
  source.playback = true;
  SessionOptions o;
  o.playback = true;
  const SessionResult r = rec.Run(&source, o);
  EXPECT_EQ(r.stop_reason, "end of playback");
  EXPECT_FALSE(r.failed());
  EXPECT_EQ(r.written, 4);
}

TEST(CaptureSession, DeviceErrorStopsAndIsReported) {
  test::ScratchDir dir;
  Rec rec(dir / "out", 1, 0);
  FakeSource source(1, -1);
  source.throw_after = 10;
  const SessionResult r = rec.Run(&source, {});
  EXPECT_EQ(r.stop_reason, "error");
  EXPECT_NE(r.device_error.find("device unplugged"), std::string::npos) << r.device_error;
  EXPECT_TRUE(r.failed());
  EXPECT_FALSE(r.write_failed);
  EXPECT_EQ(source.stops, 1);
  EXPECT_EQ(r.written, 5);  // the five complete steps before the error
}

TEST(CaptureSession, WriteFailureStopsTheRecording) {
  test::ScratchDir dir;
  Rec rec(dir / "out", 1, 0);
  rec.writer->SetWriteHook([](const FrameSet& s) {
    if (s.index == 3) throw RuntimeError("cam0/000003.colour.png", "cannot write image");
  });
  FakeSource source(1, -1);
  const SessionResult r = rec.Run(&source, {});
  EXPECT_EQ(r.stop_reason, "write error");
  EXPECT_EQ(r.index.stop_reason, "write error");
  EXPECT_TRUE(r.write_failed);
  EXPECT_NE(r.write_failure.find("cannot write image"), std::string::npos) << r.write_failure;
  EXPECT_EQ(r.index.cameras[0].written, 3);  // frames 0-2; nothing beyond the failed one
  EXPECT_EQ(ScanCameraFrames(dir / "out/cam0").size(), 3u);
}

// --- the capture layout (io/capture_layout.h) ----------------------------------------------

TEST(CaptureLayout, FrameNamesAndTheScanRule) {
  EXPECT_EQ(FrameStem(42), "000042");
  EXPECT_EQ(FrameStem(1234567), "1234567");
  EXPECT_EQ(FrameIndexOfYamlName("000042.yaml"), 42);
  EXPECT_EQ(FrameIndexOfYamlName("1234567.yaml"), 1234567);
  for (const char* other : {"42.yaml", "0000042.yaml", "000042.colour.yaml", "notes.yaml",
                            "000042.yml", "+00042.yaml", "000042.yaml~"}) {
    EXPECT_EQ(FrameIndexOfYamlName(other), -1) << other;
  }
  test::ScratchDir dir;
  const std::string cam = dir / "cam";
  fs::create_directories(cam + "/000002.yaml");  // a folder is not a frame
  for (const char* name : {"000001.yaml", "000000.yaml", "1000000.yaml", "notes.yaml"}) {
    test::WriteText(cam + "/" + name, "x");
  }
  const std::vector<std::string> frames = ScanCameraFrames(cam);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(fs::path(frames[0]).filename(), "000000.yaml");
  EXPECT_EQ(fs::path(frames[1]).filename(), "000001.yaml");
  EXPECT_EQ(fs::path(frames[2]).filename(), "1000000.yaml");  // by number, not by name
}

TEST(CaptureLayout, CameraFolderNamesAndAtomicFrames) {
  EXPECT_NO_THROW(CheckCameraFolderName("kinect0", "s"));
  EXPECT_NO_THROW(CheckCameraFolderName("cam_1-a.b", "s"));
  for (const char* bad : {"", "gt", ".hidden", "a/b", "a b", ".."}) {
    EXPECT_THROW(CheckCameraFolderName(bad, "s"), InputError) << bad;
  }
  test::ScratchDir dir;
  const cv::Mat colour(4, 4, CV_8UC3, cv::Scalar(1, 2, 3));
  const cv::Mat depth(4, 4, CV_16UC1, cv::Scalar(1000));
  FrameInfo info;
  info.camera = "cam";
  info.index = 7;
  FrameImages images;
  images.colour = &colour;
  images.depth = &depth;
  EXPECT_GT(WriteFrame(dir.path().string(), info, images), 0u);
  const FrameInfo back = ReadFrameYaml(dir / "000007.yaml");
  EXPECT_EQ(back.colour_file, "000007.colour.png");
  EXPECT_EQ(back.depth_file, "000007.depth.png");
  EXPECT_EQ(back.ir_file, "");
  // A failing image write leaves nothing of the frame behind.
  const cv::Mat empty;
  info.index = 8;
  images.ir = &empty;
  EXPECT_ANY_THROW(WriteFrame(dir.path().string(), info, images));
  EXPECT_FALSE(fs::exists(dir / "000008.colour.png"));
  EXPECT_FALSE(fs::exists(dir / "000008.yaml"));
  RemoveFrameFiles(dir.path().string(), 7);
  EXPECT_FALSE(fs::exists(dir / "000007.yaml"));
  EXPECT_FALSE(fs::exists(dir / "000007.depth.png"));
}

}  // namespace
}  // namespace hdr3d::capture
