#pragma once
// RGB-D frames out of a ROS 1 bag (io/rosbag.h, capture/ros_messages.h): which topics hold the
// colour and depth images, their camera_info, and per-frame exposure metadata; colour and depth
// paired by header stamp (TUM's associate rule, capture/dataset_lists.h); then the images of the
// pairs, in order. Two passes over the file, holding one chunk and one image at a time.
//
// Topics left empty are chosen from the bag:
//  - colour: the sensor_msgs/Image topic with a colour encoding, or a CompressedImage topic
//    (not compressedDepth); among several, those whose name says color/colour/rgb;
//  - depth: the Image topic encoded 16UC1, mono16 or 32FC1; among several, those named depth;
//  - camera_info: the CameraInfo topic sharing most leading name components with the image
//    topic (/camera/rgb/camera_info for /camera/rgb/image_raw; RealSense's
//    /device_0/sensor_1/Color_0/info/camera_info for .../Color_0/image/data);
//  - exposure: the diagnostic_msgs/KeyValue topic sharing most leading name components with the
//    colour topic (RealSense's .../Color_0/image/metadata), whose `exposure_key` entry written
//    at a colour message's bag time is that frame's exposure;
//  - depth units: RealSense's ".../option/Depth Units/value" (std_msgs/Float32, metres per code)
//    in the depth topic's sensor.
// A choice that is not unique is an InputError listing the candidates.

#include <cstdint>
#include <functional>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hdr3d/capture/ros_messages.h"

namespace hdr3d {

struct BagImportOptions {
  std::string colour_topic, depth_topic, info_topic, exposure_topic;  // "" = chosen as above
  bool no_colour = false, no_depth = false;  // import only depth / only colour
  std::string exposure_key = "Actual Exposure";
  double exposure_unit_s = 1e-6;   // the metadata's exposure unit (RealSense: microseconds)
  double max_difference_s = 0.02;  // colour and depth further apart in stamp are not paired
};

struct BagTopicSummary {
  std::string topic, type;
  size_t messages = 0;
  std::string encoding;  // Image: the first message's encoding; CompressedImage: its format
};

struct BagFramePlan {
  int64_t colour_message = -1, depth_message = -1;  // index among the topic's messages; -1 none
  uint64_t stamp_ns = 0;  // depth's header stamp (colour's when no depth; bag time when 0)
  double exposure_s = 0;  // from the metadata; 0 = none
};

struct BagPlan {
  std::vector<BagTopicSummary> topics;
  std::string colour_topic, depth_topic, info_topic, exposure_topic, depth_units_topic;
  std::optional<ros::CameraInfo> colour_info, depth_info;
  double depth_units_m = 0;     // metres per depth code from the bag; 0 = none (16-bit: take mm)
  bool depth_is_float = false;  // 32FC1 metres: written as 16-bit millimetres
  std::vector<BagFramePlan> frames;  // in stamp order
  size_t unpaired_colour = 0, unpaired_depth = 0, colour_without_exposure = 0;
};

// Pass 1: the topics, the choice, the pairing and the exposures. Throws InputError naming `path`.
BagPlan PlanBagImport(const std::string& path, const BagImportOptions& options);

// One image of a planned frame: decoded (`image`: colour BGR 8/16-bit; depth 16-bit codes, from
// 32FC1 as millimetres rounded, invalid = 0), or a CompressedImage's file bytes as stored
// (`encoded`, with `extension` ".jpg" / ".png").
struct BagImage {
  size_t frame = 0;
  bool depth = false;
  cv::Mat image;
  std::string encoded, extension;
};

// Pass 2: every image of the plan's frames, in file order.
void ReadBagImages(const std::string& path, const BagPlan& plan,
                   const std::function<void(const BagImage&)>& on_image);

}  // namespace hdr3d
