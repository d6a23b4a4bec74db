#include "parsers.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <sstream>
#include <stdexcept>

#include "hdr3d/capture/oni_frame_log.h"
#include "hdr3d/capture/recording_index.h"
#include "hdr3d/capture/ros_messages.h"
#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/io/camera_formats.h"
#include "hdr3d/io/exif_exposure.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/frame_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/rig_formats.h"
#include "hdr3d/io/rosbag.h"
#include "hdr3d/io/scene_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/photometric/response_estimation.h"

namespace hdr3d::fuzz {
namespace {

// The name readers put in their errors; the fuzz input has no file name.
constexpr const char* kSource = "fuzz-input";

[[noreturn]] void Bug(const std::string& what) { throw std::logic_error("fuzz: " + what); }

// Reads `bytes`; on acceptance writes the value back with `format`, reads that again and (when
// `exact`) checks that writing the second value gives the same text. InputError from the first
// read is the correct refusal of a bad input; from the writer it is the writer refusing to store
// a value the reader accepted (e.g. a name beginning with '['), which is allowed; from the
// second read it is a bug.
template <typename T, typename Parse, typename Format>
void YamlRoundTrip(const std::string& bytes, Parse parse, Format format, bool exact) {
  T value;
  try {
    value = parse(bytes, kSource);
  } catch (const InputError&) {
    return;
  }
  std::string text;
  try {
    text = format(value);
  } catch (const InputError&) {
    return;
  }
  T again;
  try {
    again = parse(text, "written-back");
  } catch (const InputError& e) {
    Bug(std::string("a written file is refused by its reader: ") + e.what() + "\n" + text);
  }
  if (exact && format(again) != text) Bug("writing what was read back changes the file:\n" + text);
}

void ParseRig(const std::string& bytes) {
  YamlRoundTrip<Rig>(bytes, ParseRigYaml, FormatRigYaml, true);
  (void)SniffYamlFormat(bytes);
}

void ParseResponse(const std::string& bytes) {
  YamlRoundTrip<Response>(bytes, ParseResponseYaml, FormatResponseYaml, true);
}

void ParseDepthModel(const std::string& bytes) {
  YamlRoundTrip<DepthModel>(bytes, ParseDepthModelYaml, FormatDepthModelYaml, true);
}

void ParseVirtualCamera(const std::string& bytes) {
  YamlRoundTrip<VirtualCamera>(bytes, ParseVirtualCameraYaml, FormatVirtualCameraYaml, true);
}

void ParseFrame(const std::string& bytes) {
  YamlRoundTrip<FrameInfo>(bytes, ParseFrameYaml, FormatFrameYaml, true);
}

void ParseScene(const std::string& bytes) {
  // Rotations are written as Euler angles, which read back to ~1e-15: no exact comparison.
  YamlRoundTrip<synth::Scene>(bytes, ParseSceneYaml, FormatSceneYaml, false);
}

void ParseRecording(const std::string& bytes) {
  YamlRoundTrip<capture::RecordingIndex>(bytes, capture::ParseRecordingIndex,
                                         capture::FormatRecordingIndex, true);
}

void ParseOniLog(const std::string& bytes) {
  YamlRoundTrip<capture::OniFrameLog>(bytes, capture::ParseOniFrameLog, capture::FormatOniFrameLog,
                                      true);
}

void ParseBoards(const std::string& bytes) {
  const std::string path = ScratchPath(".boards.yaml");
  WriteScratch(path, bytes);
  BoardViews views;
  try {
    views = ReadBoardsYaml(path);
  } catch (const InputError&) {
    return;
  }
  WriteBoardsYaml(path, views);
  try {
    const BoardViews again = ReadBoardsYaml(path);
    if (again.ref_from_board.size() != views.ref_from_board.size()) Bug("boards: views lost");
  } catch (const InputError& e) {
    Bug(std::string("a written boards file is refused by its reader: ") + e.what());
  }
}

void ParseExposures(const std::string& bytes) {
  try {
    for (double k : ParseExposureList(bytes, kSource)) {
      if (!std::isfinite(k) || !(k > 0)) Bug("exposure list accepted a value that is not > 0");
    }
  } catch (const InputError&) {
  }
  try {
    const std::vector<ExposureEntry> entries = ParseExposureEntries(bytes, kSource);
    for (const ExposureEntry& e : entries) {
      if (!std::isfinite(e.exposure) || !(e.exposure > 0)) {
        Bug("exposure entries accepted a value that is not > 0");
      }
      if (e.image.empty() != entries.front().image.empty()) Bug("named and unnamed lines mixed");
    }
  } catch (const InputError&) {
  }
}

// Other tools' camera files and pose lists: whatever is accepted is a valid model (or rigid
// poses), and a model written back in the same format reads back bit-identical.
// A ROS bag: its records, chunks (bz2, lz4) and every message of the types hdr3d decodes,
// strictly and then leniently (a truncated bag read up to its last complete record).
void ParseRosBag(const std::string& bytes) {
  for (const bool strict : {true, false}) {
    try {
      std::istringstream in(bytes);
      rosbag::ReadOptions options;
      options.strict = strict;
      options.max_record_bytes = uint64_t{64} << 20;
      rosbag::ReadBag(
          in, kSource, options,
          [](const std::vector<rosbag::Connection>& connections, const rosbag::Message& m) {
            std::string type;
            for (const auto& c : connections) {
              if (c.id == m.connection) type = c.type;
            }
            try {
              if (type == ros::kImageType) {
                (void)ros::ImageToMat(ros::DecodeImage(*m.data, kSource), kSource);
              } else if (type == ros::kCameraInfoType) {
                (void)ros::CameraModelOf(ros::DecodeCameraInfo(*m.data, kSource), kSource);
              } else if (type == ros::kCompressedImageType) {
                (void)ros::DecodeCompressedImage(*m.data, kSource);
              } else {
                (void)ros::DecodeKeyValue(*m.data, kSource);
              }
            } catch (const InputError&) {
            }
          });
    } catch (const InputError&) {
    }
  }
}

void ParseCameraFile(const std::string& bytes) {
  try {
    const CameraFormat format = SniffCameraFormat(bytes, kSource);
    const CameraModel model = ParseCameraModel(bytes, kSource, format);
    model.Validate("fuzz");
    std::string text;
    try {
      text = FormatCameraModel(model, format, "fuzz");
    } catch (const InputError&) {
      return;  // Open3D cannot hold skew (a JSON with a skewed matrix reads, not writes)
    }
    const CameraModel back = ParseCameraModel(text, kSource, format);
    const Intrinsics &a = model.intrinsics(), &b = back.intrinsics();
    if (a.fx != b.fx || a.fy != b.fy || a.cx != b.cx || a.cy != b.cy || a.skew != b.skew ||
        a.width != b.width || a.height != b.height ||
        model.distortion().AsArray() != back.distortion().AsArray()) {
      Bug("a camera file written back reads back different");
    }
  } catch (const InputError&) {
  }
  // Sensor pairs (Kalibr camchain, OpenCV stereo): read, written back, read again equal.
  for (PairFormat f : {PairFormat::kKalibr, PairFormat::kOpenCvStereo}) {
    try {
      const SensorPair pair = ParseSensorPair({{bytes, kSource}}, f, true, 640, 480);
      std::string text;
      try {
        text = FormatSensorPair(pair, f, true, "fuzz");
      } catch (const InputError&) {
        continue;  // Kalibr cannot hold k3 or skew; OpenCV stereo one image size
      }
      const SensorPair back = ParseSensorPair({{text, kSource}}, f, true, 640, 480);
      if (back.colour_from_depth.Matrix() != pair.colour_from_depth.Matrix() ||
          back.colour.distortion().AsArray() != pair.colour.distortion().AsArray() ||
          back.depth.intrinsics().fx != pair.depth.intrinsics().fx) {
        Bug("a sensor pair written back reads back different");
      }
    } catch (const InputError&) {
    }
  }
  for (PoseListFormat f :
       {PoseListFormat::kTum, PoseListFormat::kRedwoodLog, PoseListFormat::kColmap}) {
    try {
      for (const LabelledPose& p : ParsePoseList(bytes, kSource, f)) {
        if (!p.world_from_camera.HasValidRotation(1e-6)) Bug("a pose list gave a non-rotation");
      }
    } catch (const InputError&) {
    }
  }
}

bool SameFloats(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  if (a.empty()) return true;
  const cv::Mat ca = a.isContinuous() ? a : a.clone(), cb = b.isContinuous() ? b : b.clone();
  return std::memcmp(ca.data, cb.data, ca.total() * ca.elemSize()) == 0;
}

void ParseDepthExrInput(const std::string& bytes) {
  const std::string kind = SniffExrKind(bytes);  // never throws, never over-allocates
  (void)kind;
  DepthMap depth;
  try {
    depth = ParseDepthExr(bytes, kSource);
  } catch (const InputError&) {
    return;
  }
  const std::string path = ScratchPath(".depth.exr");
  WriteDepthExr(path, depth);
  DepthMap again;
  try {
    again = ReadDepthExr(path);
  } catch (const InputError& e) {
    Bug(std::string("a written depth EXR is refused by its reader: ") + e.what());
  }
  if (!SameFloats(depth.depth_m, again.depth_m) || !SameFloats(depth.certainty, again.certainty) ||
      !SameFloats(depth.count, again.count) || depth.model != again.model) {
    Bug("a depth EXR does not read back as written");
  }
}

void ParseRadianceExrInput(const std::string& bytes) {
  (void)SniffExrKind(bytes);
  RadianceImage radiance;
  try {
    radiance = ParseRadianceExr(bytes, kSource);
  } catch (const InputError&) {
    return;
  }
  const std::string path = ScratchPath(".radiance.exr");
  WriteRadianceExr(path, radiance);
  RadianceImage again;
  try {
    again = ReadRadianceExr(path);
  } catch (const InputError& e) {
    Bug(std::string("a written radiance EXR is refused by its reader: ") + e.what());
  }
  if (!SameFloats(radiance.light, again.light) ||
      !SameFloats(radiance.certainty, again.certainty)) {
    Bug("a radiance EXR does not read back as written");
  }
}

bool SamePoint(const Point7& a, const Point7& b) {
  return a.x == b.x && a.y == b.y && a.z == b.z && a.light_r == b.light_r &&
         a.light_g == b.light_g && a.light_b == b.light_b && a.exposure_k == b.exposure_k &&
         a.certainty == b.certainty && a.light_certainty == b.light_certainty &&
         a.camera_id == b.camera_id && a.red == b.red && a.green == b.green && a.blue == b.blue;
}

void ParsePlyInput(const std::string& bytes) {
  PointCloud7 cloud;
  try {
    cloud = ParsePly(bytes, kSource);
  } catch (const InputError&) {
    return;
  }
  for (PlyEncoding encoding : {PlyEncoding::kBinaryLittleEndian, PlyEncoding::kAscii}) {
    const std::string text = FormatPly(cloud, encoding);
    PointCloud7 again;
    try {
      again = ParsePly(text, "written-back");
    } catch (const InputError& e) {
      Bug(std::string("a written PLY is refused by its reader: ") + e.what());
    }
    if (again.size() != cloud.size()) Bug("a PLY does not read back with as many points");
    for (size_t i = 0; i < cloud.size(); ++i) {
      if (!SamePoint(cloud.points[i], again.points[i])) {
        Bug("point " + std::to_string(i) + " of a PLY does not read back as written");
      }
    }
  }
}

// The depth decoders: the format is taken from the input length so that one corpus reaches all
// four (PNG/PGM/TIFF codes as stored; NYU little-endian and standard Kinect disparity PGM; SUN).
void ParseDepthImage(const std::string& bytes) {
  static const DepthImageFormat kFormats[] = {
      DepthImageFormat::kPng16, DepthImageFormat::kKinectPgmLE, DepthImageFormat::kKinectPgm,
      DepthImageFormat::kSunRgbd};
  const DepthImageFormat format = kFormats[bytes.size() % 4];
  try {
    const cv::Mat1w raw = DecodeRawDepthImage(bytes, format, kSource);
    if (raw.empty()) Bug("a depth image decoded to nothing");
    if (format == DepthImageFormat::kKinectPgm || format == DepthImageFormat::kKinectPgmLE) {
      double lo, hi;
      cv::minMaxLoc(raw, &lo, &hi);
      if (hi > 2047) Bug("raw Kinect disparity above 2047 accepted");
    }
  } catch (const InputError&) {
  }
}

void ParseColourImage(const std::string& bytes) {
  try {
    const cv::Mat image = DecodeColourImage(bytes, kSource);
    if (image.empty() || (image.channels() != 1 && image.channels() != 3) ||
        (image.depth() != CV_8U && image.depth() != CV_16U)) {
      Bug("a colour image decoded to an unsupported layout");
    }
  } catch (const InputError&) {
  }
  try {  // its EXIF exposure (a photo's metadata, --exposures exif)
    const std::optional<ExifExposure> e = ParseExifExposure(bytes, kSource);
    if (e && !(e->exposure_time_s > 0 && e->f_number >= 0 && e->iso >= 0)) {
      Bug("an EXIF exposure that is not positive");
    }
  } catch (const InputError&) {
  }
}

}  // namespace

const std::vector<Target>& Targets() {
  static const std::vector<Target> targets = {
      {"ply", ParsePlyInput, "ParsePly, FormatPly (binary and ASCII) and ParsePly again"},
      {"rig_yaml", ParseRig, "ParseRigYaml, FormatRigYaml, SniffYamlFormat"},
      {"response_yaml", ParseResponse, "ParseResponseYaml, FormatResponseYaml"},
      {"depth_model_yaml", ParseDepthModel, "ParseDepthModelYaml, FormatDepthModelYaml"},
      {"virtual_camera_yaml", ParseVirtualCamera,
       "ParseVirtualCameraYaml, FormatVirtualCameraYaml"},
      {"frame_yaml", ParseFrame, "ParseFrameYaml, FormatFrameYaml"},
      {"scene_yaml", ParseScene, "ParseSceneYaml, FormatSceneYaml"},
      {"boards_yaml", ParseBoards, "ReadBoardsYaml, WriteBoardsYaml (via a temporary file)"},
      {"recording_yaml", ParseRecording,
       "capture::ParseRecordingIndex, capture::FormatRecordingIndex"},
      {"oni_log_yaml", ParseOniLog, "capture::ParseOniFrameLog, capture::FormatOniFrameLog"},
      {"exposure_list", ParseExposures,
       "ParseExposureList, ParseExposureEntries (shutter-time lists, Debevec's image_list.txt)"},
      {"camera_file", ParseCameraFile,
       "SniffCameraFormat, ParseCameraModel, FormatCameraModel (Open3D, ROS, OpenCV); "
       "ParseSensorPair, FormatSensorPair (Kalibr, OpenCV stereo); "
       "ParsePoseList (TUM, Redwood)"},
      {"ros_bag", ParseRosBag,
       "rosbag::ReadBag (bag 2.0, none/bz2/lz4 chunks); ros::Decode* and ImageToMat, "
       "CameraModelOf"},
      {"depth_exr", ParseDepthExrInput, "SniffExrKind, ParseDepthExr, WriteDepthExr, ReadDepthExr"},
      {"radiance_exr", ParseRadianceExrInput,
       "SniffExrKind, ParseRadianceExr, WriteRadianceExr, ReadRadianceExr"},
      {"depth_image", ParseDepthImage,
       "DecodeRawDepthImage: png16 (mm, x5000), kinect-pgm-le, kinect-pgm, sun-rgbd"},
      {"colour_image", ParseColourImage, "DecodeColourImage, ParseExifExposure"},
      {"numeric", ParseNumericInput,
       "RunMergePipeline, RenderCloud, Tonemap, MergeDepth on extreme finite values"},
  };
  return targets;
}

std::string ScratchPath(const std::string& extension) {
  std::error_code ec;
  std::string dir = "/dev/shm";
  if (!std::filesystem::is_directory(dir, ec) || access(dir.c_str(), W_OK) != 0) {
    const char* tmp = std::getenv("TMPDIR");
    dir = tmp != nullptr && *tmp != '\0' ? tmp : "/tmp";
  }
  return dir + "/hdr3d-fuzz-" + std::to_string(getpid()) + extension;
}

void WriteScratch(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw std::runtime_error("fuzz: cannot write scratch file " + path);
}

}  // namespace hdr3d::fuzz
