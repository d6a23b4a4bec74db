#pragma once
// Exposure-invariant RGB-D odometry (issue 24): the rigid motion between two frames of one RGB-D
// camera from dense photometric and geometric alignment, coarse to fine (Steinbruecker, Sturm and
// Cremers 2011; Kerl et al. 2013; the hybrid term of Open3D's compute_rgbd_odometry), except that
// the photometric term compares light, ln q with q = f^-1(p) / k through the response, not codes:
// frames taken at different exposures (a camera alternating exposures, the paper's veillance
// setting) then see the same surface equally, and clipped samples (certainty 0) take no part.
// The geometric term is projective point-to-plane ICP (KinectFusion). Every residual is weighted
// by its inverse variance (the radiance's certainty, the depth model's noise) and by Huber's
// function; a global log gain b between the frames (a response or exposure error) is estimated
// with the pose. Hand-written Gauss-Newton on Eigen: a 7x7 system per step. No file I/O.

#include <Eigen/Core>
#include <vector>

#include "hdr3d/camera/pose.h"
#include "hdr3d/camera/rig.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/photometric/radiance_image.h"

namespace hdr3d {

struct OdometryOptions {
  // Pyramid levels (each halves the resolution) and Gauss-Newton steps at each, coarsest first;
  // a level stops early when an update rotates by < 1e-5 rad and moves by < 1e-5 m.
  std::vector<int> iterations = {10, 10, 8, 6};
  // Source pixels of the two finest levels taking part: every n-th in x and y (1 = all); the
  // second level with every pixel cost 20-30% more time and gained nothing on five sequences.
  int finest_stride = 2;
  double min_depth_m = 0.1, max_depth_m = 10;  // depths outside are not used
  // Geometric pairs: a source point and its projective partner in the target must be this close
  // (metres); their normals within this angle (degrees).
  double max_distance_m = 0.07;
  double max_normal_angle_deg = 45;
  // Depth noise sigma(Z) = depth_sigma_at_1m_m * Z^2 (a disparity sensor; DepthModel::SigmaAt1mM),
  // plus depth_sigma_floor_m in quadrature.
  double depth_sigma_at_1m_m = 0.0014;
  double depth_sigma_floor_m = 0.001;
  // Photometric noise of ln q: the radiance certainty's (1 / (certainty q^2), q the luminance)
  // plus this floor in quadrature (response and interpolation error).
  double light_sigma_floor = 0.1;
  // Residuals beyond this many sigmas are down-weighted (Huber).
  double huber_sigmas = 2;
  bool photometric = true, geometric = true;  // which terms take part (at least one)
  // Estimate a global log gain b (target light = source light x e^b) with the pose; its prior
  // is N(0, gain_prior_sigma^2). Off: b = 0.
  bool estimate_gain = true;
  double gain_prior_sigma = 0.2;
  // Each term needs at least this many pairs at a level, else the level is skipped (and the
  // result is not successful when the finest level fails).
  int min_pairs = 200;
};

// One frame prepared for odometry: image pyramids of the depth sensor's vertices and normals and
// of the colour sensor's ln(luminance), both undistorted to their pinhole models. Prepare each
// frame once and use it as source and target.
class OdometryFrame {
 public:
  OdometryFrame() = default;
  // `depth` of camera.depth's size; `radiance` (may be null: geometry only) of camera.colour's
  // size, light q of one exposure (or merged), certainty 0 where clipped. Throws InputError on
  // sizes that do not fit the camera or a pyramid deeper than the images allow.
  OdometryFrame(const RigCamera& camera, const DepthMap& depth, const RadianceImage* radiance,
                const OdometryOptions& options = {});

  struct Level {
    Eigen::Matrix3d depth_k, colour_k;  // pinhole intrinsics at this level
    int depth_w = 0, depth_h = 0, colour_w = 0, colour_h = 0;
    std::vector<Eigen::Vector3f> vertex;  // depth frame, metres; NaN x = none
    std::vector<Eigen::Vector3f> normal;  // unit; NaN x = none
    // Vertex and normal side by side per pixel (x y z nx ny nz), for one fetch.
    std::vector<Eigen::Matrix<float, 6, 1>> surface;
    std::vector<float> light;           // ln q; NaN = none (clipped, no colour)
    std::vector<float> light_var;       // variance of ln q
    std::vector<float> grad_x, grad_y;  // d ln q / d pixel; NaN = none
    // The same four packed per pixel (ln q, d/dx, d/dy, variance), for one bilinear fetch.
    std::vector<Eigen::Vector4f> packed;
  };
  const std::vector<Level>& levels() const { return levels_; }
  const Pose& colour_from_depth() const { return colour_from_depth_; }
  bool has_light() const { return has_light_; }
  size_t valid_depth() const { return valid_depth_; }  // finest level

 private:
  std::vector<Level> levels_;
  Pose colour_from_depth_;
  bool has_light_ = false;
  size_t valid_depth_ = 0;
};

struct OdometryResult {
  Pose target_from_source;  // depth frames: X_target = T * X_source
  bool success = false;     // the finest level had enough pairs
  int iterations = 0;       // Gauss-Newton steps, all levels
  // At the final pose, finest level.
  size_t geometric_pairs = 0, photometric_pairs = 0;
  // Geometric pairs / the valid depth pixels taking part of the frame that has fewer.
  double fitness = 0;
  double geometric_rmse_m = 0;  // point-to-plane
  double photometric_rmse = 0;  // ln q
  double log_gain = 0;          // b: ln(target light / source light)
  // J^T W J of the last step (twist: rotation then translation, applied on the left of
  // target_from_source in the target's frame): the information of the estimate.
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Zero();
};

// The motion of `source` relative to `target` (both of the same camera), starting from `initial`.
// Deterministic. Throws InputError for bad options or frames of different cameras' sizes.
OdometryResult EstimateOdometry(const OdometryFrame& target, const OdometryFrame& source,
                                const Pose& initial, const OdometryOptions& options = {});

// A sequence: each new frame is aligned to the keyframe (starting from the keyframe's pose of the
// previous frame times the previous frame-to-frame motion, a constant-velocity guess); a frame
// becomes the keyframe when it moved more than keyframe_distance_m or keyframe_angle_deg from the
// keyframe or its fitness fell below keyframe_fitness. keyframe_distance_m = 0 aligns each frame
// to the one before (frame to frame).
struct TrackerOptions {
  OdometryOptions odometry;
  double keyframe_distance_m = 0.05, keyframe_angle_deg = 3, keyframe_fitness = 0.5;
};

class OdometryTracker {
 public:
  explicit OdometryTracker(const TrackerOptions& options = {}) : options_(options) {}
  struct Step {
    Pose world_from_frame;  // world = the first frame's depth frame
    OdometryResult result;  // against the keyframe (the first frame: default, success)
    int keyframe = 0;       // index of the frame it was aligned to
  };
  // Frames in time order; the first defines the world frame.
  Step Track(OdometryFrame frame);

 private:
  TrackerOptions options_;
  OdometryFrame keyframe_;
  Pose world_from_keyframe_, world_from_previous_, previous_motion_;  // motion: prev_from_current
  int frames_ = 0, keyframe_index_ = 0;
};

}  // namespace hdr3d
