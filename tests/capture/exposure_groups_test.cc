// Exposure groups (lib/hdr3d/capture/exposure_groups.h, issue 23): the group size from the
// option, the recorded sequence or the frames' exposures; groups by frame number, so a dropped
// frame leaves a hole and never shifts later groups; and the scan of a capture folder.

#include "hdr3d/capture/exposure_groups.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/core.hpp>

#include "hdr3d/capture/recording_index.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/capture_layout.h"
#include "hdr3d/io/yaml_io.h"
#include "test_objects.h"
#include "test_util.h"

namespace hdr3d::capture {
namespace {

namespace fs = std::filesystem;
using test::ScratchDir;

// Camera `name` with frames 0 .. n-1 cycling through `cycle`, times `scale` (an ND filter).
CameraExposures Cycling(const std::string& name, const std::vector<double>& cycle, int n,
                        double scale = 1) {
  CameraExposures c{name, {}, {}};
  for (int i = 0; i < n; ++i) {
    c.numbers.push_back(i);
    c.exposure_k.push_back(cycle[size_t(i) % cycle.size()] * scale);
  }
  return c;
}

void Drop(CameraExposures* c, int64_t number) {
  for (size_t i = 0; i < c->numbers.size(); ++i) {
    if (c->numbers[i] == number) {
      c->numbers.erase(c->numbers.begin() + long(i));
      c->exposure_k.erase(c->exposure_k.begin() + long(i));
      return;
    }
  }
  FAIL() << "no frame " << number;
}

TEST(ExposurePeriod, IsTheShortestCycleOfEveryCamera) {
  EXPECT_EQ(ExposurePeriod({Cycling("a", {1, 0.25}, 8)}, 1e-3), 2);
  EXPECT_EQ(ExposurePeriod({Cycling("a", {1, 0.5, 0.25}, 9)}, 1e-3), 3);
  EXPECT_EQ(ExposurePeriod({Cycling("a", {1, 1, 0.25}, 9)}, 1e-3), 3);  // a held exposure
  EXPECT_EQ(ExposurePeriod({Cycling("a", {1}, 5)}, 1e-3), 1);  // one exposure: every frame a group
  // One cycle and a part of the next.
  EXPECT_EQ(ExposurePeriod({Cycling("a", {1, 0.5, 0.25}, 5)}, 1e-3), 3);
  // Only one cycle, never repeated: one group of all frames.
  EXPECT_EQ(ExposurePeriod({Cycling("a", {1, 0.5, 0.25}, 3)}, 1e-3), 3);
  // ND pair: the second camera is darker throughout, with the same cycle.
  EXPECT_EQ(ExposurePeriod({Cycling("a", {1, 0.25}, 6), Cycling("b", {1, 0.25}, 6, 0.25)}, 1e-3),
            2);
  // Cameras with cycles 2 and 3 share only period 6.
  EXPECT_EQ(ExposurePeriod({Cycling("a", {1, 0.25}, 12), Cycling("b", {1, 0.5, 0.25}, 12)}, 1e-3),
            6);
}

TEST(ExposurePeriod, ToleratesMeasuredExposuresAndDroppedFrames) {
  CameraExposures measured = Cycling("a", {1, 0.25}, 8);
  for (size_t i = 0; i < measured.exposure_k.size(); ++i) {
    measured.exposure_k[i] *= 1 + (i % 3 == 0 ? 4e-4 : -3e-4);  // read-back jitter
  }
  EXPECT_EQ(ExposurePeriod({measured}, 1e-3), 2);
  // A tolerance below the jitter: only the jitter's own cycle of 6 frames repeats.
  EXPECT_EQ(ExposurePeriod({measured}, 1e-5), 6);
  CameraExposures dropped = Cycling("a", {1, 0.5, 0.25}, 9);
  Drop(&dropped, 3);
  Drop(&dropped, 4);
  EXPECT_EQ(ExposurePeriod({dropped}, 1e-3), 3);
}

TEST(ExposurePeriod, ANeverRepeatingSequenceIsOneCycle) {
  // Auto exposure drifting every frame: 20000 frames scanned quickly (each wrong period fails at
  // its first comparison), one group of all of them.
  CameraExposures drift{"a", {}, {}};
  for (int i = 0; i < 20000; ++i) {
    drift.numbers.push_back(i);
    drift.exposure_k.push_back(1 + 0.01 * i);
  }
  EXPECT_EQ(ExposurePeriod({drift}, 1e-3), 20000);
}

TEST(FormExposureGroups, SizeFromOptionThenRecordingThenExposures) {
  const std::vector<CameraExposures> cams = {Cycling("a", {1, 0.25}, 8)};
  ExposureGroupOptions o;
  ExposureGrouping g = FormExposureGroups(cams, o, "cap");
  EXPECT_EQ(g.group_size, 2);
  EXPECT_EQ(g.size_from, "exposures");
  EXPECT_EQ(g.groups.size(), 4u);
  o.recorded_cycle = 4;
  g = FormExposureGroups(cams, o, "cap");
  EXPECT_EQ(g.group_size, 4);
  EXPECT_EQ(g.size_from, "recording");
  EXPECT_EQ(g.groups.size(), 2u);
  o.group_size = 1;
  g = FormExposureGroups(cams, o, "cap");
  EXPECT_EQ(g.group_size, 1);
  EXPECT_EQ(g.size_from, "option");
  EXPECT_EQ(g.groups.size(), 8u);
  for (const ExposureGroup& group : g.groups) EXPECT_TRUE(group.complete);
}

TEST(FormExposureGroups, ADroppedFrameLeavesAHoleAndShiftsNothing) {
  std::vector<CameraExposures> cams = {Cycling("k0", {1, 0.25}, 8),
                                       Cycling("k1", {1, 0.25}, 8, 0.25)};
  Drop(&cams[1], 3);  // group 1 loses k1's dark frame
  Drop(&cams[0], 4);  // group 2 loses both frames of k0
  Drop(&cams[0], 5);
  const ExposureGrouping g = FormExposureGroups(cams, {}, "cap");
  ASSERT_EQ(g.group_size, 2);
  ASSERT_EQ(g.groups.size(), 4u);
  EXPECT_EQ(g.cameras, (std::vector<std::string>{"k0", "k1"}));
  EXPECT_TRUE(g.groups[0].complete);
  EXPECT_FALSE(g.groups[1].complete);
  EXPECT_EQ(g.groups[1].frames[1], (std::vector<int64_t>{2}));
  EXPECT_FALSE(g.groups[2].complete);
  EXPECT_EQ(g.groups[2].cameras, (std::vector<std::string>{"k1"}));
  EXPECT_EQ(g.groups[2].frames[0], (std::vector<int64_t>{4, 5}));
  // The groups after the holes are the same frames as without them.
  EXPECT_TRUE(g.groups[3].complete);
  EXPECT_EQ(g.groups[3].number, 3);
  EXPECT_EQ(g.groups[3].frames[0], (std::vector<int64_t>{6, 7}));
  EXPECT_EQ(g.empty_groups, 0);
}

TEST(FormExposureGroups, AGroupWithNoFrameIsLeftOutAndCounted) {
  CameraExposures c = Cycling("a", {1, 0.25}, 8);
  Drop(&c, 2);
  Drop(&c, 3);
  const ExposureGrouping g = FormExposureGroups({c}, {}, "cap");
  ASSERT_EQ(g.group_size, 2);
  ASSERT_EQ(g.groups.size(), 3u);
  EXPECT_EQ(g.groups[1].number, 2);
  EXPECT_EQ(g.empty_groups, 1);
}

TEST(FormExposureGroups, RefusesNoFramesAndBadNumbers) {
  EXPECT_THROW(FormExposureGroups({}, {}, "cap"), InputError);
  EXPECT_THROW(FormExposureGroups({CameraExposures{"a", {}, {}}}, {}, "cap"), InputError);
  EXPECT_THROW(FormExposureGroups({CameraExposures{"a", {3, 1}, {1, 1}}}, {}, "cap"), InputError);
  EXPECT_THROW(FormExposureGroups({CameraExposures{"a", {1, 1}, {1, 1}}}, {}, "cap"), InputError);
  ExposureGroupOptions o;
  o.group_size = -1;
  EXPECT_THROW(FormExposureGroups({Cycling("a", {1}, 2)}, o, "cap"), InputError);
}

// A capture folder written with the layout's own writer.
void WriteCapture(const std::string& dir, const std::vector<std::string>& cameras,
                  const std::vector<double>& cycle, int frames) {
  fs::create_directories(dir);
  Rig rig = test::TwoKinectRig();
  WriteRigYaml(dir + "/rig.yaml", rig);
  const cv::Mat colour(4, 4, CV_8UC3, cv::Scalar(9, 9, 9));
  const cv::Mat depth(4, 4, CV_16UC1, cv::Scalar(700));
  for (const std::string& cam : cameras) {
    fs::create_directories(dir + "/" + cam);
    for (int i = 0; i < frames; ++i) {
      FrameInfo info;
      info.camera = cam;
      info.index = i;
      info.colour_exposure_k = info.ir_exposure_k = cycle[size_t(i) % cycle.size()];
      FrameImages images;
      images.colour = &colour;
      images.depth = &depth;
      WriteFrame(dir + "/" + cam, info, images);
    }
  }
}

TEST(ReadCaptureFrames, ReadsTheRigCamerasAndTheRecordedCycle) {
  ScratchDir dir;
  const Rig rig = test::TwoKinectRig();
  const std::string cap = dir / "cap";
  WriteCapture(cap, {rig.cameras[0].name, rig.cameras[1].name}, {1, 0.25}, 4);
  fs::create_directories(cap + "/merged");  // not a rig camera: ignored
  fs::copy(cap + "/" + rig.cameras[0].name, cap + "/pipeline", fs::copy_options::recursive);
  CaptureFrames f = ReadCaptureFrames(cap);
  ASSERT_EQ(f.cameras.size(), 2u);
  EXPECT_EQ(f.cameras[0].name, rig.cameras[0].name);
  EXPECT_EQ(f.cameras[1].yaml[3], rig.cameras[1].name + "/000003.yaml");
  EXPECT_EQ(f.cameras[1].frames[3].colour_exposure_k, 0.25);
  EXPECT_EQ(f.recorded_cycle, 0);
  EXPECT_EQ(f.files_read.size(), 9u);

  // hdr3d-capture's index: 2 entries held for 2 frames each, a cycle of 4.
  RecordingIndex index;
  index.sequence = {{16, 100}, {4, 100}};
  index.hold = 2;
  for (int c = 0; c < 2; ++c) {
    RecordingCameraIndex ci;
    ci.name = rig.cameras[size_t(c)].name;
    ci.uri = "fake://" + std::to_string(c);
    ci.streams = {"colour", "depth"};
    ci.settled = ci.written = 4;
    index.cameras.push_back(ci);
  }
  WriteRecordingIndex(cap + "/recording.yaml", index);
  f = ReadCaptureFrames(cap);
  EXPECT_EQ(f.recorded_cycle, 4);
}

TEST(ReadCaptureFrames, RefusesWhatIsNotACaptureNamingIt) {
  ScratchDir dir;
  auto message = [](const std::string& path) {
    try {
      ReadCaptureFrames(path);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(dir / "nope").find("no such capture folder"), std::string::npos);
  test::WriteText(dir / "file", "x");
  EXPECT_NE(message(dir / "file").find("is not a folder"), std::string::npos);
  fs::create_directories(dir / "empty");
  EXPECT_NE(message(dir / "empty").find("has no rig.yaml"), std::string::npos);
  WriteRigYaml(dir / "empty/rig.yaml", test::TwoKinectRig());
  EXPECT_NE(message(dir / "empty").find("holds no frames"), std::string::npos);
  // A frame whose index is not its file's number.
  const std::string cap = dir / "cap";
  const std::string cam = test::TwoKinectRig().cameras[0].name;
  WriteCapture(cap, {cam}, {1}, 2);
  fs::rename(cap + "/" + cam + "/000001.yaml", cap + "/" + cam + "/000007.yaml");
  EXPECT_NE(message(cap).find("000007.yaml"), std::string::npos) << message(cap);
}

}  // namespace
}  // namespace hdr3d::capture
