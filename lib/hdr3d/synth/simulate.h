#pragma once
// Sensor simulation for hdr3d-synth: renders what each RGB-D camera of a rig sees of a Scene,
// then turns it into what the camera delivers at a given exposure — colour codes through a
// non-linear response with shot and read noise, quantisation and clipping, and structured-light
// depth that exists only where the IR pattern is neither saturated nor too dark (the failure the
// paper is about).

#include <opencv2/core/mat.hpp>

#include "hdr3d/camera/rig.h"
#include "hdr3d/cloud/point_cloud7.h"
#include "hdr3d/photometric/response.h"
#include "hdr3d/synth/scene.h"

namespace hdr3d::synth {

// Exposure of one capture: k = time x gain x ND transmission, relative to a nominal exposure.
// The ND filter of the paper covers the whole camera, so it scales both k's.
struct Exposure {
  double colour_k = 1;
  double ir_k = 1;
  bool projector_on = true;  // off for calibration views (IR lamp only): then no depth
};

// Rays of every pixel of every sensor of a rig, computed once (undistortion is iterative).
class RigRays {
 public:
  explicit RigRays(const Rig& rig);
  // Ray (x, y, 1) through the centre of pixel (u, v) of camera `c`'s colour or depth sensor.
  const cv::Mat3f& ColourCentres(int c) const { return colour_centres_[c]; }
  const cv::Mat3f& DepthCentres(int c) const { return depth_centres_[c]; }
  // Ideal normalised coordinates at pixel corners: entry (v, u) is the corner at (u-0.5, v-0.5).
  const cv::Mat2d& ColourCorners(int c) const { return colour_corners_[c]; }
  const cv::Mat2d& DepthCorners(int c) const { return depth_corners_[c]; }

 private:
  std::vector<cv::Mat3f> colour_centres_, depth_centres_;
  std::vector<cv::Mat2d> colour_corners_, depth_corners_;
};

// The noise-free truth of one camera for a static scene; rendered once, reused per exposure.
struct CameraTruth {
  cv::Mat3f radiance;    // colour sensor: light q per pixel (B G R), box-filtered over the pixel
  cv::Mat1f depth_m;     // depth sensor: Z of the first surface at the pixel centre, 0 = none
  cv::Mat1f pattern;     // IR pattern irradiance at ir_k = 1 (fraction of full scale)
  cv::Mat1f ambient_ir;  // ambient IR at ir_k = 1 (lamps, bulbs, sun), fraction of full scale
  cv::Mat1b measurable;  // 255 where structured light can measure: range, angle, projector sees
};

// Renders camera `camera` of `rig` looking at `scene`. `supersampling` n averages n x n samples
// per pixel for radiance and IR (anti-aliasing; n = 1 samples pixel centres). Depth is always
// the surface at the pixel centre. Multi-threaded over rows; the result does not depend on it.
CameraTruth RenderTruth(const Scene& scene, const Rig& rig, const RigRays& rays, int camera,
                        int supersampling);

// What the camera delivers.
struct Frame {
  cv::Mat colour;       // CV_8UC3 or CV_16UC3 (bits > 8: codes 0..2^bits-1), B G R
  cv::Mat1w depth_raw;  // raw codes of sensor.depth_model (2047 / 0 = no depth)
  cv::Mat1w ir;         // IR image, 10-bit codes 0..1023
};

// Simulates one capture from `truth` at `exposure`. Noise is drawn from `seed` alone, row by row,
// so the same seed gives the same frame whatever the thread count.
Frame SimulateCapture(const SensorModel& sensor, const CameraTruth& truth, const Exposure& exposure,
                      uint64_t seed);

// The colour response the simulation applies: f^-1(p) = (p / (2^bits - 1))^gamma per channel,
// certainty dp/d(ln q) = p / gamma, scaled to p / (2^bits - 1), and 0 at code 0 and at the
// clipped top code.
Response TrueResponse(const SensorModel& sensor);

// True surface points seen by camera `camera`'s depth sensor (one per depth pixel with a
// surface, at the pixel centre), in the rig frame, with the true light towards that camera's
// colour sensor; certainty 1, exposure 1, camera id `camera`.
PointCloud7 TruePoints(const Scene& scene, const Rig& rig, const RigRays& rays, int camera);

// A 64-bit mix of the inputs (SplitMix64), for per-camera, per-frame seeds.
uint64_t MixSeed(uint64_t a, uint64_t b, uint64_t c = 0);

}  // namespace hdr3d::synth
