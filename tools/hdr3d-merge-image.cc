// hdr3d-merge-image: differently exposed images of one colour sensor -> one HDR radiance EXR
// (paper §IV-B), the noise-optimal (inverse-variance) mean of q_i = f^-1(p_i) / k_i.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/core.hpp>

#include "common/tool.h"
#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_model.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/camera_formats.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/frame_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/response_inputs.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/motion/warp.h"
#include "hdr3d/photometric/merge_radiance.h"
#include "hdr3d/photometric/response_estimation.h"
#include "hdr3d/photometric/tonemap.h"

static int ToolMain(int argc, char** argv) {
  using namespace hdr3d;
  namespace fs = std::filesystem;
  tool::Tool t("hdr3d-merge-image",
               "Merge differently exposed images of one colour sensor into a radiance EXR (R G B "
               "light q = f^-1(p)/k, relative units, plus certainty): per pixel the mean of the "
               "per-exposure estimates weighted by the inverse of their variance under the "
               "response's noise model (shot, read and quantisation noise; a nominal sensor when "
               "the response carries none), with samples whose noise reaches the clip level "
               "treated as clipped; the certainty written is that inverse variance (1 / q^2). "
               "Two exposures of 8-bit images merge through a precomputed comparametric table "
               "(the same result, faster).");
  std::vector<std::string> images, frames;
  std::string exposures_text, exposure_file, response_path, out, tonemap_path, op_name = "reinhard",
                                                                               weighting = "noise";
  double key = 0.18, gamma = 2.2, saturation = 1.0, clip_sigmas = 3;
  std::string exr_compression;  // its default: tool::AddExrCompressionOption
  cli::App& app = t.app();
  app.add_option("images", images,
                 "Images (globs, folders, @list) with --exposures or --exposure-file; none when "
                 "the exposure file names them");
  app.add_option("--frame", frames,
                 "Instead of images: frame YAML files of one camera (capture layout; globs, "
                 "folders, @list); their colour images and colour.exposure_k are used");
  app.alias("--frames", "--frame");
  app.add_option("--exposures", exposures_text,
                 "Comma-separated exposures k (or times in s, fractions allowed), one per image; "
                 "or exif: each JPEG's EXIF time x ISO x aperture");
  app.add_option("--exposure-file", exposure_file,
                 "Exposures, one line per image: k or the time in s (decimal or fraction 1/32), "
                 "or IMAGE VALUE (images matched by name, or read from the list's folder when "
                 "no image is given), or Debevec's image_list.txt (docs/formats.md)");
  app.add_option("--response", response_path,
                 "Response YAML (hdr3d-estimate-response), or a built-in 8-bit RGB curve: srgb, "
                 "rec709 or linear")
      ->required();
  app.add_option("--weighting", weighting,
                 "noise: inverse variance under the response's noise model (the default); "
                 "certainty: the response's certainty table times k^2 (hdr3d before 2026-12); "
                 "hat: Debevec & Malik's hat on the code, a weighted mean of ln q (OpenCV's "
                 "MergeDebevec)")
      ->check(cli::IsMember({"noise", "certainty", "hat"}))
      ->capture_default_str();
  app.add_option("--clip-sigmas", clip_sigmas,
                 "noise weighting: a code whose noise band (this many standard deviations) "
                 "reaches the clip level counts as clipped")
      ->capture_default_str()
      ->check(cli::Range(0.0, 10.0));
  app.add_option("-o,--out", out, "Output radiance EXR")->required();
  app.add_option("--tonemap", tonemap_path,
                 "Also write a tonemapped 8-bit PNG (as hdr3d-tonemap: by default Reinhard's "
                 "global operator, sRGB)");
  app.add_option("--operator", op_name,
                 "Tonemap operator, as hdr3d-tonemap: reinhard, linear, log, drago, mantiuk, "
                 "reinhard-devlin")
      ->check(cli::IsMember({"reinhard", "linear", "log", "drago", "mantiuk", "reinhard-devlin"}))
      ->capture_default_str();
  app.add_option("--key", key, "Tonemap (reinhard, linear): the log-average luminance maps to this")
      ->capture_default_str()
      ->check(cli::Range(0.001, 1.0));
  app.add_option("--gamma", gamma, "Tonemap (drago, mantiuk, reinhard-devlin): display gamma")
      ->capture_default_str()
      ->check(cli::Range(0.1, 10.0));
  app.add_option("--saturation", saturation, "Tonemap (drago, mantiuk): colour saturation")
      ->capture_default_str()
      ->check(cli::Range(0.0, 10.0));
  std::string poses_path, rig_path, camera, model_path, depth_preset;
  app.add_option("--poses", poses_path,
                 "A moving camera (with --frame): warp every frame's colour into the first "
                 "frame's colour camera before merging, through the frames' depth, with "
                 "occlusion. A TUM trajectory or Redwood .log (world from the depth sensor, "
                 "metres; e.g. hdr3d-odometry's): a frame's pose is the one labelled with its "
                 "timestamp_s (within 1 ms), or with its index when the frames have no times; "
                 "needs --rig and a depth model");
  app.add_option("--rig", rig_path, "With --poses: rig YAML holding the frames' camera");
  double consistency = 3;
  app.add_option("--consistency", consistency,
                 "With --poses (noise weighting): a warped sample that differs from the first "
                 "frame's own by more than this many standard deviations (of their difference, "
                 "from the noise model) is dropped, as is one this far below the first frame's "
                 "clip bound where it is clipped; 0 = keep every warped sample")
      ->capture_default_str()
      ->check(cli::Range(0.0, 100.0));
  app.add_option("--camera", camera, "With --poses: the rig camera (default: the frames')");
  auto* model_opt = app.add_option("--depth-model", model_path,
                                   "With --poses: depth model YAML that decodes the frames' raw "
                                   "depth images");
  tool::AddDepthPresetOption(app, depth_preset, model_opt,
                             "none (with --poses, give it or --depth-model)");
  tool::AddExrCompressionOption(app, exr_compression);
  return t.Run(argc, argv, [&] {
    TonemapOptions tonemap;
    tonemap.op = ParseTonemapOperator(op_name, "--operator");
    tonemap.key = key;
    tonemap.gamma = gamma;
    tonemap.saturation = saturation;
    t.Stage("read");
    const auto start_read = std::chrono::steady_clock::now();
    std::vector<std::string> files;
    std::vector<double> exposures;
    std::vector<std::string> frame_files;  // the frame of each exposure, with --frame
    if (!frames.empty()) {
      if (!images.empty()) throw InputError("--frame", "give images or --frame, not both");
      std::string first_frame, first_camera;
      for (const std::string& f : tool::ExpandInputs(frames, {".yaml"})) {
        frame_files.push_back(f);
        const FrameInfo info = ReadFrameYaml(f);
        // Frames of one camera: a response and exposures are a sensor's.
        if (first_frame.empty()) {
          first_frame = f;
          first_camera = info.camera;
        }
        CheckFrameCamera(info, f, first_camera,
                         "camera '" + first_camera + "' (of " + QuoteName(first_frame) +
                             "): merge frames of one camera");
        if (info.colour_file.empty()) throw InputError(f, "frame has no colour image");
        files.push_back((fs::path(f).parent_path() / info.colour_file).string());
        exposures.push_back(info.colour_exposure_k);
      }
    } else {
      const ImageExposures listed = ResolveImageExposures(
          tool::ExpandInputs(images, tool::kColourImageExtensions), exposures_text, exposure_file);
      files = listed.files;
      exposures = listed.exposures;
    }
    if (!frames.empty() && (!exposures_text.empty() || !exposure_file.empty())) {
      throw InputError("--frame", "take their exposures from the frames: no --exposures");
    }
    if (files.empty()) throw InputError("images", "no images given");
    if (files.size() != exposures.size()) {
      throw InputError("--exposures", std::to_string(exposures.size()) + " exposures for " +
                                          std::to_string(files.size()) + " images");
    }
    const bool moving = !poses_path.empty();
    if (moving && frames.empty()) throw InputError("--poses", "needs --frame (frames with depth)");
    if (moving != !rig_path.empty()) {
      throw InputError(moving ? "--rig" : "--poses",
                       "--poses and --rig go together (warping needs the camera)");
    }
    if (!moving && (!camera.empty() || !model_path.empty() || !depth_preset.empty())) {
      throw InputError(!camera.empty()       ? "--camera"
                       : !model_path.empty() ? "--depth-model"
                                             : "--preset",
                       "needs --poses");
    }
    if (moving && model_path.empty() && depth_preset.empty()) {
      throw InputError("--depth-model", "give --depth-model or --preset with --poses");
    }
    std::vector<std::string> inputs = files;
    std::vector<FrameInfo> infos;
    if (moving) {
      for (const std::string& f : frame_files) {
        infos.push_back(ReadFrameYaml(f));
        if (infos.back().depth_file.empty()) throw InputError(f, "frame has no depth image");
        inputs.push_back((fs::path(f).parent_path() / infos.back().depth_file).string());
      }
      inputs.push_back(poses_path);
      inputs.push_back(rig_path);
      if (!model_path.empty()) inputs.push_back(model_path);
    }
    if (!IsResponsePreset(response_path)) inputs.push_back(response_path);
    if (!exposure_file.empty()) inputs.push_back(exposure_file);
    std::vector<std::string> outputs = {out};
    if (!tonemap_path.empty()) outputs.push_back(tonemap_path);
    t.DeclareIO(inputs, outputs);
    if (!tonemap_path.empty()) CheckImageOutputName(tonemap_path);
    std::vector<cv::Mat> mats;
    for (const std::string& f : files) {
      mats.push_back(ReadColourImage(f));
      if (mats.back().size() != mats.front().size() || mats.back().type() != mats.front().type()) {
        throw InputError(f, "differs in size or type from " + files.front());
      }
    }
    // A built-in response takes the images' bit depth and channels.
    const Response response = ReadResponse(response_path, mats.front().depth() == CV_16U ? 16 : 8,
                                           mats.front().channels());
    const auto seconds = [](std::chrono::steady_clock::time_point since) {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
    };
    t.Time("read", seconds(start_read));
    t.Stage("merge");
    auto start = std::chrono::steady_clock::now();
    MergeRadianceOptions merge;
    merge.weighting = weighting == "hat"         ? MergeRadianceOptions::Weighting::kHat
                      : weighting == "certainty" ? MergeRadianceOptions::Weighting::kCertainty
                                                 : MergeRadianceOptions::Weighting::kNoiseOptimal;
    merge.clip_sigmas = clip_sigmas;
    RadianceImage radiance;
    nlohmann::json warp_report = nlohmann::json::array();
    CompensatedExposures moved;
    size_t inconsistent = 0;
    if (moving) {
      t.Stage("warp");
      const Rig rig = ReadRigYaml(rig_path);
      if (camera.empty()) camera = infos.front().camera;
      const int c = rig.Find(camera);
      if (c < 0) {
        throw InputError(rig_path,
                         "has no camera '" + camera +
                             (app.count("--camera") ? "' (--camera)" : "' (the frames')"));
      }
      const RigCamera& cam = rig.cameras[c];
      const DepthModel model = model_path.empty() ? DepthModel::Preset(depth_preset, "--preset")
                                                  : ReadDepthModelYaml(model_path);
      const std::vector<LabelledPose> trajectory = ReadPoseListFile(poses_path);
      const bool by_index = FramesWithoutTimes(infos);
      std::vector<ExposureFrame> exposure_frames;
      for (size_t i = 0; i < infos.size(); ++i) {
        const FrameInfo& info = infos[i];
        // The frame's pose: labelled with its time (within 1 ms) or, without times, its index.
        const LabelledPose* found = nullptr;
        for (const LabelledPose& p : trajectory) {
          char* end = nullptr;
          const double label = std::strtod(p.label.c_str(), &end);
          if (end == p.label.c_str() || *end != 0) continue;
          const bool match =
              by_index ? label == info.index : std::abs(label - info.timestamp_s) <= 1e-3;
          if (match) {
            if (found != nullptr) {
              throw InputError(poses_path, "has two poses for " + frame_files[i]);
            }
            found = &p;
          }
        }
        if (found == nullptr) {
          char what[96];
          if (by_index) {
            std::snprintf(what, sizeof what, "index %d", info.index);
          } else {
            std::snprintf(what, sizeof what, "timestamp %.6f s", info.timestamp_s);
          }
          throw InputError(poses_path, std::string("has no pose labelled with the ") + what +
                                           " of " + frame_files[i]);
        }
        const std::string depth_file =
            (fs::path(frame_files[i]).parent_path() / info.depth_file).string();
        ExposureFrame frame;
        frame.image = mats[i];
        frame.depth = DecodeDepth(
            ReadRawDepthImage(depth_file, ParseDepthImageFormat(info.depth_format, "depth.format")),
            model);
        tool::CheckSensorSize(depth_file, frame.depth.width(), frame.depth.height(),
                              cam.depth.width(), cam.depth.height(),
                              camera + "'s depth sensor in " + rig_path);
        tool::CheckSensorSize(files[i], mats[i].cols, mats[i].rows, cam.colour.width(),
                              cam.colour.height(), camera + "'s colour sensor in " + rig_path);
        frame.world_from_depth = found->world_from_camera;
        exposure_frames.push_back(std::move(frame));
      }
      moved = WarpExposuresToFirst(exposure_frames, cam, model, response.levels());
      for (size_t i = 0; i < moved.stats.size(); ++i) {
        const ColourWarpStats& st = moved.stats[i];
        warp_report.push_back({{"frame", frame_files[i]},
                               {"warped", i == 0 ? mats[0].total() : st.warped},
                               {"occluded", st.occluded},
                               {"outside", st.outside},
                               {"no_depth", st.no_depth}});
      }
      t.Time("warp", seconds(start));
      start = std::chrono::steady_clock::now();
      t.Stage("merge");
    }
    try {
      if (moving) {
        merge.reference_consistency_sigmas = consistency;
        radiance = MergeRadianceMasked(moved.images, moved.present, exposures, response, merge,
                                       &inconsistent);
      } else {
        radiance = MergeRadiance(mats, exposures, response, merge);
      }
    } catch (const InputError& e) {
      // An exposure out of the merge's range: name where the exposures came from.
      if (e.source() != "exposures") throw;
      size_t i = 0;  // the reason begins "exposure <i> "
      if (std::sscanf(e.reason().c_str(), "exposure %zu", &i) != 1 || i >= frame_files.size()) {
        i = 0;
      }
      const std::string source = !frame_files.empty()     ? frame_files[i]
                                 : !exposure_file.empty() ? exposure_file
                                                          : "--exposures";
      throw InputError(source, frame_files.empty() ? "" : "colour.exposure_k", e.reason());
    }
    t.Time("merge", seconds(start));
    t.Stage("write", out);
    start = std::chrono::steady_clock::now();
    WriteRadianceExr(out, radiance, ParseExrCompression(exr_compression, "--exr-compression"));
    t.Time("write", seconds(start));
    if (!tonemap_path.empty()) {
      t.Stage("tonemap");
      start = std::chrono::steady_clock::now();
      const cv::Mat display = Tonemap(radiance, tonemap);
      t.Time("tonemap", seconds(start));
      t.Stage("write", tonemap_path);
      start = std::chrono::steady_clock::now();
      WriteImage(tonemap_path, display);
      t.Time("write_tonemap", seconds(start));
    }
    t.report()["parameters"] = {{"exposures", exposures},
                                {"weighting", weighting},
                                {"clip_sigmas", clip_sigmas},
                                {"noise_model", response.EffectiveNoise().source},
                                {"motion_compensated", moving},
                                {"consistency", moving ? consistency : 0.0},
                                {"operator", op_name},
                                {"key", key},
                                {"gamma", gamma},
                                {"saturation", saturation}};
    t.report()["results"] = {
        {"width", radiance.light.cols},
        {"height", radiance.light.rows},
        {"merge_method",
         !moving && MergeRadianceUsesTable(mats, response) ? "comparametric-table" : "general"},
        {"no_certainty_fraction",
         double(cv::countNonZero(radiance.certainty == 0)) / radiance.certainty.total()}};
    if (moving) {
      t.report()["results"]["warp"] = warp_report;
      t.report()["results"]["depth_from_other_frames"] = moved.depth_from_others;
      t.report()["results"]["depth_filled"] = moved.depth_filled;
      t.report()["results"]["depth_far"] = moved.depth_far;
      t.report()["results"]["inconsistent_samples"] = inconsistent;
    }
  });
}

int main(int argc, char** argv) { return hdr3d::tool::Main(argc, argv, ToolMain); }
