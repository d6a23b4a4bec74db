// The device-independent core of hdr3d-capture: exposure sequences and the k mapping, the
// bounded queue, timestamp pairing, the sequencer against simulated devices (latency, per-frame
// read-back, devices that ignore settings), the recording writer (layout, drops on a slow disk,
// failures, a real full file system when tmpfs can be mounted), the index and the .oni side-car.

#include <gtest/gtest.h>
#include <sys/mount.h>

#include <atomic>
#include <filesystem>
#include <opencv2/core.hpp>
#include <random>
#include <thread>

#include "hdr3d/capture/bounded_queue.h"
#include "hdr3d/capture/capture_controller.h"
#include "hdr3d/capture/exposure_sequence.h"
#include "hdr3d/capture/frame_pairing.h"
#include "hdr3d/capture/oni_frame_log.h"
#include "hdr3d/capture/recording_index.h"
#include "hdr3d/capture/recording_writer.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/frame_io.h"
#include "hdr3d/io/image_io.h"
#include "test_util.h"

namespace hdr3d::capture {
namespace {

namespace fs = std::filesystem;
using test::ScratchDir;

// --- exposure sequences ----------------------------------------------------------------------

TEST(CaptureExposureSequence, CyclesWithHoldAndMapsToK) {
  const ExposureSequence s = ExposureSequence::Parse("16,4", "100,200", 2, "--exposures-ms");
  ASSERT_EQ(s.entries().size(), 2u);
  // Steps 0, 1 hold entry 0; 2, 3 entry 1; then around again.
  const double expect_ms[] = {16, 16, 4, 4, 16, 16, 4};
  for (int step = 0; step < 7; ++step) EXPECT_EQ(s.At(step).exposure_ms, expect_ms[step]) << step;
  EXPECT_EQ(s.At(2).gain, 200);
  // k = ms / nominal x gain / 100 x ND.
  EXPECT_DOUBLE_EQ(ExposureK(s.At(0), 16), 1.0);
  EXPECT_DOUBLE_EQ(ExposureK(s.At(2), 16), 0.5);
  EXPECT_DOUBLE_EQ(ExposureK(s.At(2), 16, 0.25), 0.125);
  EXPECT_DOUBLE_EQ(ExposureK({33, 100}, 16.5), 2.0);
}

TEST(CaptureExposureSequence, RefusesBadInput) {
  EXPECT_THROW(ExposureSequence::Parse("16,x", "", 1, "o"), InputError);
  EXPECT_THROW(ExposureSequence::Parse("16,-4", "", 1, "o"), InputError);
  EXPECT_THROW(ExposureSequence::Parse("", "", 1, "o"), InputError);
  EXPECT_THROW(ExposureSequence::Parse("16,4,2", "100,100", 1, "o"), InputError);
  EXPECT_THROW(ExposureSequence::Parse("16", "", 0, "o"), InputError);
  EXPECT_THROW(ExposureK({16, 100}, 0), InputError);
  EXPECT_THROW(ExposureK({16, 100}, 16, 1.5), InputError);
  EXPECT_EQ(ParseStreamList("colour,depth,ir", "s").size(), 3u);
  EXPECT_THROW(ParseStreamList("colour,colour", "s"), InputError);
  EXPECT_THROW(ParseStreamList("rgb", "s"), InputError);
}

// --- bounded queue ---------------------------------------------------------------------------

TEST(CaptureBoundedQueue, DropsAndCountsWhenFullNeverGrows) {
  BoundedQueue<int> q(3);
  int accepted = 0;
  for (int i = 0; i < 10; ++i) accepted += q.TryPush(i);
  EXPECT_EQ(accepted, 3);
  EXPECT_EQ(q.dropped(), 7u);
  EXPECT_EQ(q.size(), 3u);
  EXPECT_EQ(q.high_water(), 3u);
  EXPECT_EQ(*q.Pop(), 0);  // first in, first out
  EXPECT_TRUE(q.TryPush(10));
  q.Close();
  EXPECT_FALSE(q.TryPush(11));
  std::vector<int> rest;
  while (auto v = q.Pop()) rest.push_back(*v);
  EXPECT_EQ(rest, (std::vector<int>{1, 2, 10}));
}

TEST(CaptureBoundedQueue, BlockingPushWaitsForTheConsumer) {
  BoundedQueue<int> q(2);
  std::atomic<int> consumed{0};
  std::thread consumer([&] {
    while (auto v = q.Pop()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      consumed += *v;
    }
  });
  for (int i = 1; i <= 50; ++i) ASSERT_TRUE(q.Push(i));
  q.Close();
  consumer.join();
  EXPECT_EQ(consumed.load(), 50 * 51 / 2);  // nothing lost
  EXPECT_EQ(q.dropped(), 0u);
  EXPECT_LE(q.high_water(), 2u);
}

// --- pairing ---------------------------------------------------------------------------------

TEST(CaptureStreamPairer, PairsNearestWithinToleranceAndCountsTheRest) {
  StreamPairer<int> p(2, 16000);
  std::vector<StreamPairer<int>::Group> groups;
  // Colour every 33.3 ms; depth 5 ms later, with frame 3's depth lost and a stray depth frame.
  for (int i = 0; i < 8; ++i) {
    const int64_t t = i * 33333;
    p.Add(0, t, i);
    if (i != 3) p.Add(1, t + 5000, 100 + i);
    if (i == 5) p.Add(1, t + 20000, 999);  // 20 ms after colour 5, 13.3 ms before colour 6
    for (auto& g : p.Poll(false)) groups.push_back(std::move(g));
  }
  for (auto& g : p.Poll(true)) groups.push_back(std::move(g));
  ASSERT_EQ(groups.size(), 8u);
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(groups[i].master, i);
    if (i == 3) {
      EXPECT_FALSE(groups[i].others[0].has_value()) << "colour 3 has no depth within 16 ms";
    } else {
      ASSERT_TRUE(groups[i].others[0].has_value()) << i;
      EXPECT_EQ(*groups[i].others[0], 100 + i) << i;
    }
  }
  EXPECT_EQ(p.unpaired(1), 1);  // the stray frame
  EXPECT_EQ(p.skew(1).count, 7);
  EXPECT_EQ(p.skew(1).max_abs_us, 5000);
  EXPECT_NEAR(p.skew(1).mean_abs_us(), 5000, 1e-9);
}

TEST(CaptureStreamPairer, AStalledStreamDoesNotHoldTheMaster) {
  StreamPairer<int> p(2, 10000, 4);
  size_t resolved = 0;
  for (int i = 0; i < 20; ++i) {
    p.Add(0, i * 33333, i);
    resolved += p.Poll(false).size();
  }
  EXPECT_GE(resolved, 15u);  // at most max_pending wait
  EXPECT_LE(p.pending(), 5u);
}

TEST(CaptureNearestPairs, MatchesTwoClocks) {
  SkewStats s;
  const std::vector<int64_t> a = {0, 33333, 66666, 100000};
  const std::vector<int64_t> b = {2000, 36000, 140000};
  const std::vector<int64_t> m = NearestPairs(a, b, 10000, &s);
  EXPECT_EQ(m, (std::vector<int64_t>{0, 1, -1, -1})) << "66666 is 30.7 ms from 36000: beyond 10 ms";
  EXPECT_EQ(s.count, 2);
  EXPECT_EQ(s.max_abs_us, 2667);
}

// --- the sequencer against simulated devices --------------------------------------------------

// A device whose sensors take a setting a number of frames after it is applied (latency 0: from
// the next frame), optionally reporting the setting of each frame, optionally ignoring settings.
class FakeDevice : public ExposureControl {
 public:
  FakeDevice(int latency, bool per_frame, bool honours = true)
      : latency_(latency), per_frame_(per_frame), honours_(honours) {}

  bool CanControl(StreamKind) const override { return true; }
  std::optional<ExposureSetting> Apply(StreamKind stream, const ExposureSetting& s) override {
    ExposureSetting quantised{std::round(s.exposure_ms), std::round(s.gain)};
    if (honours_)
      pending_.push_back({frame_ + 1 + latency_, stream == StreamKind::kColour, quantised});
    return quantised;
  }

  // The next frame: its number and the settings its sensors run at.
  void Advance() {
    ++frame_;
    for (const Pending& p : pending_) {
      if (p.from_frame == frame_) (p.colour ? colour_ : ir_) = p.setting;
    }
  }
  // A frame whose pixels encode the setting it was exposed at (so labels can be checked).
  RawFrame Frame(StreamKind kind, int64_t offset_us = 0) const {
    const ExposureSetting& s = kind == StreamKind::kColour ? colour_ : ir_;
    RawFrame f;
    f.stream = kind;
    f.frame_index = frame_;
    f.timestamp_us = frame_ * 33333 + offset_us;
    f.host_time_s = frame_ / 30.0;
    f.image = cv::Mat(2, 2, CV_16UC1, cv::Scalar(s.exposure_ms * 1000 + s.gain));
    if (per_frame_) f.applied = s;
    return f;
  }

 private:
  struct Pending {
    int64_t from_frame;
    bool colour;
    ExposureSetting setting;
  };
  int latency_;
  bool per_frame_, honours_;
  int64_t frame_ = 0;
  ExposureSetting colour_{30, 100}, ir_{30, 100};  // "auto exposure" until told otherwise
  std::vector<Pending> pending_;
};

// Collects what a recording writer would get.
class Collector : public FrameSetSink {
 public:
  bool Submit(FrameSet&& s) override {
    if (refuse_every > 0 && ++calls % refuse_every == 0) return false;
    sets.push_back(std::move(s));
    return true;
  }
  void Skip(int, int64_t index) override { skipped.push_back(index); }
  std::vector<FrameSet> sets;
  std::vector<int64_t> skipped;
  int refuse_every = 0, calls = 0;
};

double EncodedMs(const cv::Mat& image) { return std::floor(image.at<uint16_t>(0, 0) / 1000.0); }

struct SequenceRun {
  std::vector<FrameSet> sets;
  DeviceStats stats;
  std::vector<int64_t> skipped;
};

SequenceRun RunSequence(FakeDevice* device, int frames, int settle, int64_t steps,
                        int drop_depth_of_frame = -1, bool passive = false) {
  ControllerOptions o;
  o.sequence = ExposureSequence::Parse("16,4", "", 1, "test");
  o.nominal_exposure_ms = 16;
  o.settle_frames = settle;
  o.frames = steps;
  o.pair_tolerance_us = 16000;
  o.max_settle_frames = 20;
  DeviceSetup setup;
  setup.camera = "cam";
  setup.streams = {StreamKind::kColour, StreamKind::kDepth};
  setup.control = passive ? nullptr : device;
  Collector sink;
  CaptureController c(o, {setup}, &sink);
  c.Start();
  for (int i = 0; i < frames && !(c.Done() && c.Pending() == 0); ++i) {
    device->Advance();
    c.OnFrame(0, device->Frame(StreamKind::kColour));
    if (i + 1 != drop_depth_of_frame) c.OnFrame(0, device->Frame(StreamKind::kDepth, 1000));
  }
  c.Flush();
  return {std::move(sink.sets), c.stats()[0], sink.skipped};
}

// Every recorded frame carries the setting it was really exposed at, and the steps follow the
// sequence 16, 4, 16, 4, ...
void ExpectCorrectlyLabelled(const std::vector<FrameSet>& sets) {
  for (size_t i = 0; i < sets.size(); ++i) {
    const FrameSet& s = sets[i];
    ASSERT_TRUE(s.colour && s.depth) << i;
    EXPECT_EQ(s.index, static_cast<int64_t>(i));
    const double want = i % 2 == 0 ? 16 : 4;
    EXPECT_EQ(s.colour_setting.exposure_ms, want) << "step " << i;
    EXPECT_EQ(EncodedMs(s.colour->image), want) << "step " << i << ": frame exposed differently";
    EXPECT_EQ(EncodedMs(s.depth->image), s.ir_setting.exposure_ms) << "step " << i;
    EXPECT_DOUBLE_EQ(s.colour_k, want / 16);
    EXPECT_DOUBLE_EQ(s.ir_k, want / 16);
  }
}

TEST(CaptureController, AlternatesEveryFrameOnAPromptDevice) {
  for (bool per_frame : {true, false}) {
    FakeDevice device(0, per_frame);
    const SequenceRun r = RunSequence(&device, 40, 0, 12);
    ASSERT_EQ(r.sets.size(), 12u) << "per_frame " << per_frame;
    ExpectCorrectlyLabelled(r.sets);
    // Only the arming frame settles: the exposure changes on every frame.
    EXPECT_EQ(r.stats.settling, 1);
    for (size_t i = 1; i < r.sets.size(); ++i) {
      EXPECT_EQ(r.sets[i].frame_index, r.sets[i - 1].frame_index + 1);
    }
  }
}

TEST(CaptureController, LateDeviceWithPerFrameReadbackIsLabelledRight) {
  FakeDevice device(1, true);
  const SequenceRun r = RunSequence(&device, 60, 0, 10);
  ASSERT_EQ(r.sets.size(), 10u);
  ExpectCorrectlyLabelled(r.sets);
  EXPECT_GE(r.stats.settling, 10);  // a frame lost to every change
}

TEST(CaptureController, LateDeviceWithoutReadbackNeedsSettleFrames) {
  {
    FakeDevice device(1, false);
    const SequenceRun r = RunSequence(&device, 60, 0, 10);
    int wrong = 0;
    for (const FrameSet& s : r.sets)
      wrong += EncodedMs(s.colour->image) != s.colour_setting.exposure_ms;
    EXPECT_GT(wrong, 0) << "without settle frames a late device's frames are mislabelled";
  }
  FakeDevice device(1, false);
  const SequenceRun r = RunSequence(&device, 60, 1, 10);
  ASSERT_EQ(r.sets.size(), 10u);
  ExpectCorrectlyLabelled(r.sets);
}

TEST(CaptureController, ADeviceThatIgnoresSettingsIsAnError) {
  FakeDevice device(0, true, /*honours=*/false);
  try {
    RunSequence(&device, 60, 0, 10);
    FAIL() << "expected an error";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("does not apply the requested exposure"),
              std::string::npos)
        << e.what();
  }
}

TEST(CaptureController, PassiveRecordsEveryFrameWithWhatTheDeviceReports) {
  FakeDevice device(0, true);
  const SequenceRun r = RunSequence(&device, 8, 0, 0, -1, /*passive=*/true);
  ASSERT_EQ(r.sets.size(), 8u);
  for (const FrameSet& s : r.sets) {
    EXPECT_TRUE(s.colour_known);
    EXPECT_EQ(s.colour_setting.exposure_ms, 30);  // what the device ran at
    EXPECT_DOUBLE_EQ(s.colour_k, 30.0 / 16);
  }
}

TEST(CaptureController, MissingPartnerSkipsTheStepAndDropsAreCounted) {
  FakeDevice device(0, true);
  const SequenceRun r = RunSequence(&device, 40, 0, 10, /*drop_depth_of_frame=*/5);
  // Frame 5 is step 3 (frame 1 arms, frames 2.. are steps 0..).
  EXPECT_EQ(r.skipped, (std::vector<int64_t>{3}));
  EXPECT_EQ(r.stats.incomplete, 1);
  EXPECT_EQ(r.sets.size(), 9u);
  EXPECT_EQ(r.stats.stream[1].received, r.stats.stream[0].received - 1);

  ControllerOptions o;
  o.sequence = ExposureSequence::Parse("16,4", "", 1, "test");
  DeviceSetup setup;
  setup.camera = "cam";
  setup.streams = {StreamKind::kColour};
  FakeDevice d2(0, true);
  setup.control = &d2;
  Collector sink;
  sink.refuse_every = 3;
  CaptureController c(o, {setup}, &sink);
  c.Start();
  for (int i = 0; i < 13; ++i) {
    d2.Advance();
    c.OnFrame(0, d2.Frame(StreamKind::kColour));
  }
  c.Flush();
  EXPECT_EQ(c.stats()[0].steps, 12);
  EXPECT_EQ(c.stats()[0].dropped, 4);
  EXPECT_EQ(c.stats()[0].submitted, 8);
}

// --- the recording writer --------------------------------------------------------------------

FrameSet MakeSet(int64_t index, int size, uint64_t seed) {
  FrameSet s;
  s.camera = "cam";
  s.index = index;
  s.timestamp_s = index / 30.0;
  s.colour_setting = {index % 2 ? 4.0 : 16.0, 100};
  s.ir_setting = s.colour_setting;
  s.colour_known = s.ir_known = true;
  s.colour_k = s.ir_k = s.colour_setting.exposure_ms / 16;
  cv::RNG rng(seed);
  RawFrame c, d;
  c.stream = StreamKind::kColour;
  c.image = cv::Mat(size, size, CV_8UC3);
  rng.fill(c.image, cv::RNG::UNIFORM, 0, 256);
  d.stream = StreamKind::kDepth;
  d.image = cv::Mat(size, size, CV_16UC1);
  rng.fill(d.image, cv::RNG::UNIFORM, 0, 6000);
  s.colour = c;
  s.depth = d;
  return s;
}

RecordingIndex OneCamera() {
  RecordingIndex index;
  RecordingCameraIndex c;
  c.name = "cam";
  c.uri = "fake://0";
  c.streams = {"colour", "depth"};
  index.cameras.push_back(c);
  index.sequence = {{16, 100}, {4, 100}};
  return index;
}

bool HasTemporaries(const fs::path& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.path().filename().string().find(".tmp") != std::string::npos) return true;
  }
  return false;
}

// Every frame the index lists is complete and readable; nothing beyond `settled` is on disk;
// once the recording is `finished`, no temporary either (mid-recording, the frame being written
// may be one).
void ExpectConsistent(const std::string& out, const RecordingIndex& index, bool finished = true) {
  const RecordingCameraIndex& c = index.cameras[0];
  for (int64_t i = 0; i < c.settled + 50; ++i) {
    char stem[16];
    std::snprintf(stem, sizeof(stem), "%06d", static_cast<int>(i));
    const std::string yaml = out + "/cam/" + stem + ".yaml";
    if (c.IsWritten(i)) {
      ASSERT_TRUE(fs::exists(yaml)) << yaml;
      const FrameInfo f = ReadFrameYaml(yaml);
      EXPECT_EQ(f.index, i);
      EXPECT_FALSE(ReadColourImage(out + "/cam/" + f.colour_file).empty());
      EXPECT_FALSE(
          ReadRawDepthImage(out + "/cam/" + f.depth_file, DepthImageFormat::kPng16).empty());
    } else {
      EXPECT_FALSE(fs::exists(yaml)) << yaml << " exists but the index does not list it";
      EXPECT_FALSE(fs::exists(out + "/cam/" + stem + ".colour.png")) << stem;
    }
  }
  if (finished) {
    EXPECT_FALSE(HasTemporaries(out));
  }
}

TEST(CaptureRecordingWriter, WritesTheCaptureLayoutAndAnIndex) {
  ScratchDir dir;
  WriterOptions o;
  o.out = dir / "rec";
  std::vector<FrameSet> sets;
  {
    RecordingWriter w(o, OneCamera());
    EXPECT_FALSE(ReadRecordingIndex(w.index_path()).complete);  // written at the start
    for (int i = 0; i < 6; ++i) {
      sets.push_back(MakeSet(i, 24, i));
      ASSERT_TRUE(w.Submit(FrameSet(sets.back())));
    }
    const RecordingIndex index = w.Finish("frames", false);
    EXPECT_EQ(index.cameras[0].written, 6);
  }
  const RecordingIndex index = ReadRecordingIndex(o.out + "/recording.yaml");
  EXPECT_TRUE(index.complete);
  EXPECT_EQ(index.stop_reason, "frames");
  EXPECT_EQ(index.cameras[0].settled, 6);
  ExpectConsistent(o.out, index);
  for (int i = 0; i < 6; ++i) {
    char stem[16];
    std::snprintf(stem, sizeof(stem), "%06d", i);
    const FrameInfo f = ReadFrameYaml(o.out + "/cam/" + stem + ".yaml");
    EXPECT_DOUBLE_EQ(f.colour_exposure_k, i % 2 ? 0.25 : 1.0);
    EXPECT_DOUBLE_EQ(f.ir_exposure_k, i % 2 ? 0.25 : 1.0);
    EXPECT_DOUBLE_EQ(f.exposure_time_s, i % 2 ? 0.004 : 0.016);
    EXPECT_DOUBLE_EQ(f.gain, 1.0);
    EXPECT_DOUBLE_EQ(f.timestamp_s, i / 30.0);
    EXPECT_EQ(f.colour_bits, 8);
    const cv::Mat colour = ReadColourImage(o.out + "/cam/" + f.colour_file);
    EXPECT_EQ(cv::norm(colour, sets[i].colour->image, cv::NORM_INF), 0) << "colour " << i;
    const cv::Mat depth =
        ReadRawDepthImage(o.out + "/cam/" + f.depth_file, DepthImageFormat::kPng16);
    EXPECT_EQ(cv::norm(depth, sets[i].depth->image, cv::NORM_INF), 0) << "depth " << i;
  }
}

TEST(CaptureRecordingWriter, ASlowDiskDropsVisiblyAndTheIndexStaysConsistent) {
  ScratchDir dir;
  WriterOptions o;
  o.out = dir / "rec";
  o.queue_capacity = 2;
  o.threads = 1;
  // 200 ms per set: even when a loaded machine stretches the producer's 2 ms sleeps tenfold, the
  // disk takes at most a few of the 30 sets while they arrive (20 ms made the test flaky).
  o.simulated_write_delay_ms = 200;
  o.index_interval_s = 0;
  RecordingWriter w(o, OneCamera());
  int refused = 0;
  for (int i = 0; i < 30; ++i) {
    refused += !w.Submit(MakeSet(i, 16, i));
    std::this_thread::sleep_for(std::chrono::milliseconds(2));  // 500 sets/s into a 5/s disk
    if (i == 15) ExpectConsistent(o.out, ReadRecordingIndex(w.index_path()), false);  // mid-way
  }
  const RecordingIndex index = w.Finish("frames", false);
  EXPECT_GT(refused, 10);
  EXPECT_EQ(w.stats().dropped_queue, refused);
  EXPECT_EQ(index.cameras[0].dropped_queue, refused);
  EXPECT_EQ(index.cameras[0].written + refused, 30);
  EXPECT_EQ(index.cameras[0].settled, 30);
  EXPECT_LE(w.stats().queue_high_water, 2u);
  ExpectConsistent(o.out, ReadRecordingIndex(w.index_path()));
}

TEST(CaptureRecordingWriter, AFailedWriteStopsWithACompletePrefix) {
  ScratchDir dir;
  WriterOptions o;
  o.out = dir / "rec";
  o.threads = 2;
  RecordingWriter w(o, OneCamera());
  w.SetWriteHook([](const FrameSet& s) {
    if (s.index == 4)
      throw RuntimeError("cam/000004.colour.png", "cannot write image (disk full?)");
  });
  for (int i = 0; i < 10; ++i) {
    w.Submit(MakeSet(i, 16, i));
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const RecordingIndex index = w.Finish("frames", false);
  EXPECT_TRUE(w.failed());
  EXPECT_NE(w.failure().find("000004"), std::string::npos) << w.failure();
  EXPECT_EQ(index.stop_reason, "write error");
  EXPECT_TRUE(index.complete);
  EXPECT_EQ(index.cameras[0].settled, 4);
  EXPECT_EQ(index.cameras[0].written, 4);
  ExpectConsistent(o.out, ReadRecordingIndex(w.index_path()));
}

TEST(CaptureRecordingWriter, StopsBeforeTheFreeSpaceReserve) {
  ScratchDir dir;
  WriterOptions o;
  o.out = dir / "rec";
  o.min_free_bytes = uint64_t{1} << 62;  // more than any disk has
  RecordingWriter w(o, OneCamera());
  w.Submit(MakeSet(0, 16, 0));
  const RecordingIndex index = w.Finish("frames", false);
  EXPECT_TRUE(w.disk_full());
  EXPECT_NE(w.failure().find("disk nearly full"), std::string::npos) << w.failure();
  EXPECT_EQ(index.stop_reason, "disk full");
  EXPECT_EQ(index.cameras[0].written, 0);
  ExpectConsistent(o.out, ReadRecordingIndex(w.index_path()));
}

// A real full file system: a 600 KiB tmpfs (needs root; skipped otherwise).
TEST(CaptureRecordingWriter, AFullFileSystemStopsCleanly) {
  ScratchDir dir;
  const std::string mnt = dir / "tiny";
  fs::create_directories(mnt);
  if (mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=600k") != 0) {
    GTEST_SKIP() << "cannot mount a tmpfs here (" << std::strerror(errno)
                 << "): the injected-failure test covers the logic";
  }
  struct Unmount {
    std::string path;
    ~Unmount() { umount2(path.c_str(), MNT_DETACH); }
  } unmount{mnt};
  WriterOptions o;
  o.out = mnt + "/rec";
  RecordingWriter w(o, OneCamera());
  int i = 0;
  while (!w.failed() && i < 400) {
    w.Submit(MakeSet(i, 96, i));  // ~40 KiB of incompressible pixels per set
    ++i;
    std::this_thread::sleep_for(std::chrono::milliseconds(3));
  }
  const RecordingIndex index = w.Finish("frames", false);
  ASSERT_TRUE(w.failed()) << "600 KiB never filled";
  EXPECT_TRUE(w.disk_full()) << w.failure();
  EXPECT_NE(w.failure().find("disk full"), std::string::npos) << w.failure();
  EXPECT_GT(index.cameras[0].written, 3);
  // The final index fits in the space the failed frame left (or the previous one stays).
  const RecordingIndex on_disk = ReadRecordingIndex(w.index_path());
  if (w.index_error().empty()) {
    EXPECT_TRUE(on_disk.complete);
    EXPECT_EQ(on_disk.stop_reason, "disk full");
  }
  ExpectConsistent(o.out, on_disk);
}

// --- the index and the .oni side-car -----------------------------------------------------------

TEST(CaptureRecordingIndex, RoundTripsAndRefusesInconsistentCounts) {
  RecordingIndex index = OneCamera();
  index.complete = true;
  index.stop_reason = "SIGINT";
  index.oni = "rec.oni";
  RecordingCameraIndex& c = index.cameras[0];
  c.settled = 10;
  c.written = 7;
  c.dropped_queue = 2;
  c.dropped_incomplete = 1;
  c.dropped = {{3, 4}, {8, 8}};
  const RecordingIndex back = ParseRecordingIndex(FormatRecordingIndex(index), "index");
  EXPECT_TRUE(back.complete);
  EXPECT_EQ(back.stop_reason, "SIGINT");
  EXPECT_EQ(back.oni, "rec.oni");
  ASSERT_EQ(back.sequence.size(), 2u);
  EXPECT_EQ(back.sequence[1].exposure_ms, 4);
  EXPECT_EQ(back.cameras[0].dropped, c.dropped);
  EXPECT_EQ(back.cameras[0].streams, c.streams);
  EXPECT_TRUE(back.cameras[0].IsWritten(2));
  EXPECT_FALSE(back.cameras[0].IsWritten(4));
  EXPECT_FALSE(back.cameras[0].IsWritten(10));
  c.written = 8;  // counts that do not add up
  EXPECT_THROW(FormatRecordingIndex(index), InputError);
}

TEST(CaptureOniFrameLog, RoundTripsAndMatchesPlayedFramesByContent) {
  cv::Mat a(4, 5, CV_8UC3, cv::Scalar(1, 2, 3)), b = a.clone();
  b.at<cv::Vec3b>(3, 4)[2] = 4;
  EXPECT_EQ(FrameHash(a), FrameHash(a.clone()));
  EXPECT_NE(FrameHash(a), FrameHash(b));
  EXPECT_LT(FrameHash(a), uint64_t{1} << 52);
  // A row view with padding hashes like its compact copy.
  cv::Mat wide(4, 8, CV_8UC3, cv::Scalar(1, 2, 3));
  EXPECT_EQ(FrameHash(wide(cv::Rect(0, 0, 5, 4))), FrameHash(a));

  OniFrameLog log;
  log.camera = "cam";
  log.uri = "hdr3d-synth://0";
  log.nominal_exposure_ms = 16;
  const uint64_t same = FrameHash(a);
  log.streams.push_back({StreamKind::kColour,
                         {{1000000, 1, same, {16, 100}, true},
                          {1033333, 2, FrameHash(b), {4, 100}, true},
                          {1066666, 3, same, {16, 200}, true},
                          {1100000, 4, 12345, {}, false}}});
  const OniFrameLog back = ParseOniFrameLog(FormatOniFrameLog(log), "log");
  ASSERT_NE(back.Find(StreamKind::kColour), nullptr);
  const auto& frames = back.Find(StreamKind::kColour)->frames;
  ASSERT_EQ(frames.size(), 4u);
  EXPECT_EQ(frames[1].hash, FrameHash(b));
  EXPECT_EQ(frames[2].setting.gain, 200);
  EXPECT_FALSE(frames[3].known);
  // Played back: timestamps start at 0; entries 0 and 2 share a hash.
  OniFrameMatcher m(frames);
  const FrameLogEntry* e = m.Match(FrameHash(b), 33333);  // unique: fixes the offset
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->frame_index, 2);
  e = m.Match(same, 66666);
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->frame_index, 3) << "the timestamp picks between identical images";
  e = m.Match(same, 0);
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->frame_index, 1);
  EXPECT_EQ(m.Match(777, 0), nullptr);
}

}  // namespace
}  // namespace hdr3d::capture
