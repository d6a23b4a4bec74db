// The numeric fuzz target (docs/robustness.md): arithmetic on extreme finite input. The bytes are
// not a file format but the values of a small valid input, so that every execution reaches the
// fusion, rendering and tonemapping code with arbitrary finite floats (up to +-3.4e38, down to
// denormals):
//   byte 0   bit 0: 0 = clouds, 1 = depth maps; the other bits choose options
//   clouds:  byte 1 options, byte 2 points of cloud A (1 + b % 8), byte 3 of cloud B (b % 9),
//            then 9 floats per point (x y z r g b k c lc, little-endian IEEE bit patterns;
//            non-finite patterns become +-FLT_MAX, light, exposure and certainties their
//            magnitude, exposure 0 the smallest float)
//            -> RunMergePipeline (order-free fusion or eq. 10-11), RenderCloud of the merged
//            cloud from a 16 x 12 virtual camera, Tonemap with one of the six operators
//   depth:   byte 1 options, byte 2 width (1 + b % 8), byte 3 height (1 + b % 8), byte 4 maps
//            (1 + b % 3), then 2 floats per pixel per map (depth, certainty; magnitudes)
//            -> MergeDepth (eq. 8 or first-valid) with a disparity or a metric model
// Each stage must accept (then every output value is finite and valid) or refuse with
// InputError; anything else (a sanitizer report: NaN or an out-of-range float converted to an
// index; a non-finite output) is a bug.

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "hdr3d/camera/rig.h"
#include "hdr3d/cloud/merge_pipeline.h"
#include "hdr3d/cloud/point_cloud7.h"
#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/depth/merge_depth.h"
#include "hdr3d/photometric/tonemap.h"
#include "hdr3d/render/render.h"
#include "parsers.h"

namespace hdr3d::fuzz {
namespace {

constexpr const char* kSourceName = "fuzz-input";

[[noreturn]] void Bug(const std::string& what) { throw std::logic_error("fuzz numeric: " + what); }

// Reads the bytes in order; past the end every byte is 0.
class Reader {
 public:
  explicit Reader(const std::string& bytes) : bytes_(bytes) {}
  uint8_t Byte() { return pos_ < bytes_.size() ? static_cast<uint8_t>(bytes_[pos_++]) : 0; }
  bool AtEnd() const { return pos_ >= bytes_.size(); }
  // Any finite float: non-finite bit patterns become +-FLT_MAX.
  float Finite() {
    uint32_t bits = 0;
    for (int i = 0; i < 4; ++i) bits |= static_cast<uint32_t>(Byte()) << (8 * i);
    float v;
    std::memcpy(&v, &bits, sizeof v);
    return std::isfinite(v) ? v : std::copysign(FLT_MAX, v);
  }
  float Magnitude() { return std::fabs(Finite()); }

 private:
  const std::string& bytes_;
  size_t pos_ = 0;
};

bool AllFinite(const cv::Mat& m) {
  if (m.empty()) return true;
  cv::Mat flat = m.reshape(1);
  for (int y = 0; y < flat.rows; ++y) {
    const float* p = flat.ptr<float>(y);
    for (int x = 0; x < flat.cols; ++x) {
      if (!std::isfinite(p[x])) return false;
    }
  }
  return true;
}

PointCloud7 ReadCloud(Reader* in, int n) {
  PointCloud7 cloud;
  for (int i = 0; i < n && !in->AtEnd(); ++i) {
    Point7 p;
    p.x = in->Finite();
    p.y = in->Finite();
    p.z = in->Finite();
    p.light_r = in->Magnitude();
    p.light_g = in->Magnitude();
    p.light_b = in->Magnitude();
    p.exposure_k = in->Magnitude();
    if (!(p.exposure_k > 0)) p.exposure_k = FLT_MIN;
    p.certainty = in->Magnitude();
    p.light_certainty = in->Magnitude();
    cloud.points.push_back(p);
  }
  return cloud;
}

void CheckCloud(const PointCloud7& cloud, const char* what) {
  try {
    cloud.Validate(what);
  } catch (const InputError& e) {
    Bug(std::string("a valid input gave an invalid ") + what + ": " + e.what());
  }
}

void Clouds(Reader* in) {
  const uint8_t options = in->Byte();
  const int na = 1 + in->Byte() % 8, nb = in->Byte() % 9;
  std::vector<PointCloud7> clouds;
  clouds.push_back(ReadCloud(in, na));
  if (nb > 0) clouds.push_back(ReadCloud(in, nb));
  for (const PointCloud7& c : clouds) {
    try {
      c.Validate(kSourceName);
    } catch (const InputError&) {
      return;  // cannot happen by construction; kept so that the target stays honest
    }
  }

  MergePipelineOptions merge;
  merge.method =
      (options & 1) ? MergePipelineOptions::Method::kPaper : MergePipelineOptions::Method::kFuse;
  if (options & 2) merge.merge.depth_model = DepthModel::MetricMillimetres();
  PointCloud7 merged;
  try {
    merged = RunMergePipeline(clouds, nullptr, {}, merge).merged;
  } catch (const InputError&) {
    return;
  }
  CheckCloud(merged, "merged cloud");
  AssignDisplayColours(&merged, DisplayColours::kNormalised);

  VirtualCamera camera;
  camera.name = "fuzz";
  Intrinsics k;
  k.fx = k.fy = 16;
  k.cx = 8;
  k.cy = 6;
  k.width = 16;
  k.height = 12;
  camera.model = CameraModel(k, Distortion{});
  RenderOptions render;
  render.fill_holes_px = (options & 4) ? 2 : 0;
  RenderResult r;
  try {
    r = RenderCloud(merged, camera, nullptr, render);
  } catch (const InputError&) {
    return;
  }
  if (!AllFinite(r.radiance.light) || !AllFinite(r.radiance.certainty) ||
      !AllFinite(r.depth.depth_m) || !AllFinite(r.depth.certainty)) {
    Bug("a render of a valid cloud is not finite");
  }
  try {
    r.depth.Validate("rendered depth");
  } catch (const InputError& e) {
    Bug(std::string("a rendered depth map is invalid: ") + e.what());
  }

  TonemapOptions tonemap;
  const TonemapOptions::Operator ops[] = {TonemapOptions::Operator::kReinhardGlobal,
                                          TonemapOptions::Operator::kLinear,
                                          TonemapOptions::Operator::kLog,
                                          TonemapOptions::Operator::kDrago,
                                          TonemapOptions::Operator::kMantiuk,
                                          TonemapOptions::Operator::kReinhardDevlin};
  tonemap.op = ops[(options >> 3) % 6];
  try {
    const cv::Mat out = Tonemap(r.radiance, tonemap);
    if (out.size() != r.radiance.light.size()) Bug("a tonemap changes the image size");
  } catch (const InputError&) {
  }
}

void Depths(Reader* in) {
  const uint8_t options = in->Byte();
  const int w = 1 + in->Byte() % 8, h = 1 + in->Byte() % 8, n = 1 + in->Byte() % 3;
  std::vector<DepthMap> maps;
  for (int m = 0; m < n; ++m) {
    DepthMap map;
    map.depth_m = cv::Mat1f(h, w, 0.0f);
    map.certainty = cv::Mat1f(h, w, 0.0f);
    map.count = cv::Mat1b(h, w, uint8_t{0});
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const float d = in->Magnitude(), c = in->Magnitude();
        map.depth_m(y, x) = d;
        map.certainty(y, x) = d > 0 ? c : 0.0f;
        map.count(y, x) = d > 0 && c > 0;
      }
    }
    maps.push_back(map);
  }
  const DepthModel model =
      (options & 1) ? DepthModel::MetricMillimetres() : DepthModel::KinectDisparity();
  MergeDepthOptions merge;
  merge.rule = (options & 2) ? MergeDepthOptions::Rule::kFirstValid
                             : MergeDepthOptions::Rule::kCertaintyWeighted;
  DepthMap merged;
  try {
    for (const DepthMap& m : maps) m.Validate(kSourceName);
    merged = MergeDepth(maps, model, merge);
  } catch (const InputError&) {
    return;
  }
  try {
    merged.Validate("merged depth");
  } catch (const InputError& e) {
    Bug(std::string("merging valid depth maps gave an invalid one: ") + e.what());
  }
}

}  // namespace

void ParseNumericInput(const std::string& bytes) {
  // OpenCV's parallel loops (the fusion's) run serially here: the same results, and no worker
  // threads spinning beside the fuzzer.
  static const bool serial = (cv::setNumThreads(0), true);
  (void)serial;
  Reader in(bytes);
  if (in.Byte() & 1) {
    Depths(&in);
  } else {
    Clouds(&in);
  }
}

}  // namespace hdr3d::fuzz
