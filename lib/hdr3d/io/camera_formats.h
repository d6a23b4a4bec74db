#pragma once
// Camera models and poses in other tools' formats (docs/formats.md, "Other tools' camera
// files"): import into hdr3d's types and export from them, so a rig can be built from the files
// people already have and used by the tools they already use.
//
//  - open3d: Open3D's PinholeCameraIntrinsic JSON (width, height, intrinsic_matrix column-major;
//    no distortion: exporting a distorted model is refused).
//  - ros: ROS camera_info YAML (camera_calibration_parsers: image_width, image_height,
//    camera_name, camera_matrix, distortion_model plumb_bob, distortion_coefficients,
//    rectification_matrix, projection_matrix).
//  - opencv: the calibration sample's YAML/XML (image_width, image_height, camera_matrix,
//    distortion_coefficients as !!opencv-matrix), as cv::FileStorage reads and writes it.
//  - colmap: COLMAP's cameras.txt (the first camera; SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL,
//    RADIAL, OPENCV, FULL_OPENCV with k4..k6 = 0). COLMAP's pixel (0, 0) is the top-left
//    pixel's corner: its principal point is hdr3d's plus 0.5.
// Pose lists: the TUM RGB-D trajectory format ("timestamp tx ty tz qx qy qz qw", world from
// camera), the Redwood / Open3D .log format ("id id id+1" then the 4 x 4 world from camera) and
// COLMAP's images.txt (per image "IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME", camera from
// world, then a line of 2-D points, possibly empty; the label is NAME).
//
// Parse* take the text (no file I/O) and throw InputError naming `source` and the field or line.

#include <string>
#include <vector>

#include "hdr3d/camera/camera_model.h"
#include "hdr3d/camera/pose.h"

namespace hdr3d {

enum class CameraFormat { kOpen3d, kRos, kOpenCv, kColmap };

// "open3d" / "ros" / "opencv" / "colmap"; throws InputError naming `option` otherwise.
CameraFormat ParseCameraFormat(const std::string& name, const std::string& option);
std::string ToString(CameraFormat format);
// The format of a file's text: JSON with intrinsic_matrix -> open3d; a YAML with
// distortion_model or camera_name -> ros; a YAML or XML with camera_matrix -> opencv. Throws
// InputError naming `source` when it is none of them (a hdr3d YAML file is named as such).
CameraFormat SniffCameraFormat(const std::string& text, const std::string& source);

// One sensor's model from a file of `format`. Validated.
CameraModel ParseCameraModel(const std::string& text, const std::string& source,
                             CameraFormat format);
// The file text of one sensor's model; `name` is ROS's camera_name. Throws InputError (source
// `name`) when the format cannot hold the model (Open3D: distortion or skew).
std::string FormatCameraModel(const CameraModel& model, CameraFormat format,
                              const std::string& name);

// A model from a row-major 3 x 3 matrix [fx skew cx; 0 fy cy; 0 0 1] and 0, 4, 5 or 8 distortion
// coefficients (k1 k2 p1 p2 [k3 [k4 k5 k6 = 0]]), as ROS and OpenCV hold them. Validated; throws
// InputError naming `source`.
CameraModel CameraModelFromMatrix(int width, int height, const double* k_row_major,
                                  const std::vector<double>& distortion, const std::string& source);

// One pose of a pose list: its label (TUM: the timestamp as written; Redwood: the frame id) and
// world_from_camera.
struct LabelledPose {
  std::string label;
  Pose world_from_camera;
};
enum class PoseListFormat { kTum, kRedwoodLog, kColmap };
// "tum" / "redwood" / "colmap"; throws InputError naming `option` otherwise.
PoseListFormat ParsePoseListFormat(const std::string& name, const std::string& option);
// A pose list's format from its text: lines of 8 numbers -> tum, of 3 then 4 x 4 -> redwood,
// of 10 fields (IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME) -> colmap.
PoseListFormat SniffPoseListFormat(const std::string& text, const std::string& source);
// Rotations are re-orthonormalised when within 1e-4 of a rotation (quaternions are normalised;
// printed matrices carry 6 digits), refused otherwise.
std::vector<LabelledPose> ParsePoseList(const std::string& text, const std::string& source,
                                        PoseListFormat format);
std::string FormatPoseList(const std::vector<LabelledPose>& poses, PoseListFormat format);
// The pose list in file `path` (at most 256 MiB): its format `format` ("auto": sniffed from the
// text, else a ParsePoseListFormat name; a bad name is an InputError naming `format_option`).
std::vector<LabelledPose> ReadPoseListFile(const std::string& path,
                                           const std::string& format = "auto",
                                           const std::string& format_option = "--pose-format");

}  // namespace hdr3d
