#pragma once
// Two sensors and their extrinsic in other tools' formats (docs/formats.md, "Other tools' camera
// files"): the colour and depth (IR) sensors of one RGB-D camera, as a stereo calibration writes
// them.
//
//  - kalibr: Kalibr's camchain YAML (cam0, cam1: camera_model pinhole, intrinsics [fu fv pu pv],
//    distortion_model radtan (k1 k2 r1 r2) or none, resolution [w h]; cam1's T_cn_cnm1 the 4 x 4
//    cam1_from_cam0). One camera is a registered sensor pair.
//  - opencv-stereo: OpenCV's stereo calibration YAML/XML (samples/cpp/stereo_calib.cpp:
//    intrinsics.yml with M1 D1 M2 D2, extrinsics.yml with R T, where X2 = R X1 + T), one file or
//    both; image_width / image_height when present (stereo_calib writes none: give the size).
//
// The first sensor (cam0, camera 1) is the depth sensor and the second the colour sensor unless
// `depth_first` is false: then the file's extrinsic is colour_from_depth as hdr3d's rig holds it
// (the paper's IR -> colour [R t]), and a round trip is bit-identical.
//
// Parse* take the text (no file I/O) and throw InputError naming `source` and the field.

#include <optional>
#include <string>
#include <vector>

#include "hdr3d/camera/camera_model.h"
#include "hdr3d/camera/pose.h"
#include "hdr3d/camera/rig.h"

namespace hdr3d {

struct SensorPair {
  CameraModel colour, depth;
  Pose colour_from_depth;
};

enum class PairFormat { kKalibr, kOpenCvStereo };

// "kalibr" / "opencv-stereo"; throws InputError naming `option` otherwise.
PairFormat ParsePairFormat(const std::string& name, const std::string& option);
std::string ToString(PairFormat format);
// The pair format of a file's text, if it is one: a YAML with cam0 and intrinsics -> kalibr; a
// YAML/XML with M1 or R and T -> opencv-stereo.
std::optional<PairFormat> SniffPairFormat(const std::string& text);

struct TextFile {
  std::string text, source;
};

// `files`: one Kalibr camchain, or the OpenCV stereo file(s) (keys taken from each in turn).
// `size`: the image size when the files give none (width, height > 0), else {0, 0}.
SensorPair ParseSensorPair(const std::vector<TextFile>& files, PairFormat format, bool depth_first,
                           int width = 0, int height = 0);

// Two sensors calibrated separately or as a stereo pair (hdr3d-calibrate --images with
// --right-images: hdr3d-virtual-camera files, each with its ref_from_camera): the pair, with
// colour_from_depth = ref_from_colour^-1 * ref_from_depth.
SensorPair SensorPairFromCameras(const VirtualCamera& first, const VirtualCamera& second,
                                 bool depth_first);

// The file text. Kalibr has no k3: a model with k3 != 0 is refused (InputError naming `name`);
// a registered pair (one model, identity extrinsic) is written as one Kalibr camera.
std::string FormatSensorPair(const SensorPair& pair, PairFormat format, bool depth_first,
                             const std::string& name);

}  // namespace hdr3d
