// hdr3d-import: RGB-D data recorded elsewhere -> the capture layout (docs/capture-layout.md),
// so that every hdr3d stage and the pipeline (examples/Makefile) read it: a TUM RGB-D sequence
// folder (rgb.txt / depth.txt associated by timestamp), a Redwood / Open3D folder (color/,
// depth/, rgbd.match, a camera JSON), or lists of colour and depth images (paired in order) with
// their exposures. Images are linked in place (symbolic links), or copied with --copy.

#include <algorithm>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "common/tool.h"
#include "hdr3d/camera/rgbd_presets.h"
#include "hdr3d/capture/bag_import.h"
#include "hdr3d/capture/dataset_lists.h"
#include "hdr3d/capture/nominal_rig.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/camera_formats.h"
#include "hdr3d/io/capture_layout.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/response_inputs.h"
#include "hdr3d/io/yaml_io.h"

namespace fs = std::filesystem;

namespace {

using namespace hdr3d;

struct ImportFrame {
  std::string colour, depth;  // source paths ("" = none); --bag: the names written
  double timestamp_s = 0;
  double exposure_k = 1;
  std::string depth_format = "png16";
};

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

// The TUM preset a sequence folder's name implies (rgbd_dataset_freiburg2_desk -> tum-fr2).
std::string TumPresetOfFolder(const fs::path& dir) {
  fs::path normal = fs::absolute(dir).lexically_normal();
  if (normal.filename().empty()) normal = normal.parent_path();  // "seq/" or "."
  const std::string name = Lower(normal.filename().string());
  for (const char* k : {"1", "2", "3"}) {
    if (name.find(std::string("freiburg") + k) != std::string::npos)
      return std::string("tum-fr") + k;
  }
  return "";
}

}  // namespace

static int ToolMain(int argc, char** argv) {
  tool::Tool t("hdr3d-import",
               "Import RGB-D frames recorded elsewhere into the capture layout "
               "(docs/capture-layout.md): a TUM RGB-D sequence folder (rgb.txt and depth.txt, "
               "associated by timestamp as TUM's associate.py does), a Redwood/Open3D folder "
               "(color/ and depth/, paired by rgbd.match or by order; its camera JSON gives the "
               "rig), or --colour and --depth images paired in order, with exposures "
               "(--exposures, --exposure-file) for a Wyckoff set, or a ROS 1 bag (--bag: "
               "sensor_msgs/Image or CompressedImage topics with their CameraInfo, and "
               "RealSense's per-frame exposure metadata). Writes OUT/rig.yaml, "
               "OUT/depth-model.yaml and OUT/<camera>/NNNNNN.yaml; the images are linked in "
               "place, or copied with --copy (a bag's are written as PNG, or as the JPEG/PNG "
               "bytes a CompressedImage holds).");
  BagImportOptions bag_options;
  std::string nyu_dir, bag_path, tum_dir, redwood_dir, rig_path, camera_preset,
      camera = "camera", depth_preset, model_path, out, exposures_text, exposure_file;
  std::vector<std::string> colour_args, depth_args;
  double max_difference_s = 0.02;
  bool copy = false;
  cli::App& app = t.app();
  auto* tum_opt =
      app.add_option("--tum", tum_dir, "A TUM RGB-D sequence folder (rgb.txt, depth.txt)");
  auto* redwood_opt =
      app.add_option("--redwood", redwood_dir,
                     "A Redwood / Open3D RGB-D folder (color/, depth/, optional rgbd.match and "
                     "camera JSON)")
          ->excludes(tum_opt);
  auto* bag_opt =
      app.add_option("--bag", bag_path, "A ROS 1 bag (format 2.0; uncompressed, bz2 or lz4 chunks)")
          ->excludes(tum_opt)
          ->excludes(redwood_opt);
  auto* nyu_opt =
      app.add_option("--nyu", nyu_dir,
                     "An NYU Depth v2 raw scene folder (d-*.pgm, r-*.ppm; paired as the "
                     "toolbox's get_synched_frames; camera preset nyu)")
          ->excludes(tum_opt)
          ->excludes(redwood_opt)
          ->excludes(bag_opt);
  app.add_option("--colour-topic", bag_options.colour_topic,
                 "--bag: the colour Image or CompressedImage topic (default: the one colour "
                 "topic, or the one named color/colour/rgb)")
      ->needs(bag_opt);
  app.add_option("--depth-topic", bag_options.depth_topic,
                 "--bag: the depth Image topic, 16UC1/mono16 codes or 32FC1 metres (default: "
                 "the one such topic, or the one named depth)")
      ->needs(bag_opt);
  app.add_option("--info-topic", bag_options.info_topic,
                 "--bag: the CameraInfo topic that gives the rig (default: the one nearest the "
                 "colour topic by name, e.g. /camera/rgb/camera_info)")
      ->needs(bag_opt);
  app.add_option("--exposure-topic", bag_options.exposure_topic,
                 "--bag: the diagnostic_msgs/KeyValue metadata topic (default: the one nearest "
                 "the colour topic, e.g. RealSense's .../Color_0/image/metadata)")
      ->needs(bag_opt);
  app.add_option("--exposure-key", bag_options.exposure_key,
                 "--bag: the metadata key of each frame's exposure time")
      ->capture_default_str()
      ->needs(bag_opt);
  app.add_option("--exposure-unit-s", bag_options.exposure_unit_s,
                 "--bag: the metadata exposure's unit, seconds (RealSense: microseconds)")
      ->capture_default_str()
      ->check(cli::PositiveNumber)
      ->needs(bag_opt);
  app.add_flag("--no-colour", bag_options.no_colour, "--bag: import depth images only")
      ->needs(bag_opt);
  app.add_flag("--no-depth", bag_options.no_depth, "--bag: import colour images only")
      ->needs(bag_opt);
  app.add_option("--colour", colour_args,
                 "Colour images (globs, folders, @list), frame i the i-th; with --depth, paired "
                 "in order")
      ->excludes(tum_opt)
      ->excludes(redwood_opt)
      ->excludes(bag_opt)
      ->excludes(nyu_opt);
  app.add_option("--depth", depth_args, "Raw depth images (16-bit PNG), paired in order")
      ->excludes(tum_opt)
      ->excludes(redwood_opt)
      ->excludes(bag_opt)
      ->excludes(nyu_opt);
  app.add_option("--exposures", exposures_text,
                 "With --colour: comma-separated exposures k (or times in s), one per image; or "
                 "exif: each JPEG's EXIF time x ISO x aperture")
      ->excludes(tum_opt)
      ->excludes(redwood_opt);
  app.add_option("--exposure-file", exposure_file,
                 "With --colour: an exposure list (docs/formats.md: values, IMAGE VALUE, or "
                 "Debevec's image_list.txt, which may name the images instead of --colour)")
      ->excludes(tum_opt)
      ->excludes(redwood_opt);
  app.add_option("--max-difference-s", max_difference_s,
                 "--tum, --bag: colour and depth frames further apart than this are not paired, "
                 "seconds")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  auto* rig_opt = app.add_option(
      "--rig", rig_path, "The rig the frames were taken with (its first camera, or --camera)");
  app.add_option("--camera-preset", camera_preset,
                 "Instead of --rig: a registered camera's published model: " + RgbdPresetNames() +
                     ". Default: --tum's from its folder name (freiburg1/2/3), --redwood's "
                     "camera JSON, --bag's CameraInfo, else a nominal model of the image size "
                     "(with a warning)")
      ->excludes(rig_opt);
  app.add_option("--camera", camera, "The camera's name (its folder); with --rig, a rig camera")
      ->capture_default_str();
  auto* model_opt = app.add_option("--depth-model", model_path,
                                   "The depth images' model YAML (copied to OUT/depth-model.yaml)");
  tool::AddDepthPresetOption(app, depth_preset, model_opt,
                             "tum for --tum and the TUM camera presets; --bag: RealSense's "
                             "'Depth Units' option where recorded; else mm");
  app.add_flag("--copy", copy, "Copy the images instead of linking them");
  app.add_option("-o,--out", out, "Output capture folder (created; must not exist or be empty)")
      ->required();
  return t.Run(argc, argv, [&] {
    std::vector<ImportFrame> frames;
    std::vector<std::string> inputs;
    std::string rig_source;  // what the rig was made from, for the report
    CameraModel from_dataset;
    bool have_dataset_model = false;
    BagPlan bag_plan;
    bool depth_from_bag = false;  // the bag's depth units make the depth model
    if (!bag_path.empty()) {
      CheckRegularInputFile(bag_path);
      inputs = {bag_path};
      bag_options.max_difference_s = max_difference_s;
      bag_plan = PlanBagImport(bag_path, bag_options);
      const uint64_t t0 = bag_plan.frames.front().stamp_ns;
      for (size_t i = 0; i < bag_plan.frames.size(); ++i) {
        const BagFramePlan& f = bag_plan.frames[i];
        frames.push_back({"", "", static_cast<double>(f.stamp_ns - t0) * 1e-9,
                          f.exposure_s > 0 ? f.exposure_s : 1.0});
      }
      if (bag_plan.colour_info && bag_plan.depth_info && rig_path.empty() &&
          camera_preset.empty()) {
        const CameraModel c = ros::CameraModelOf(*bag_plan.colour_info, bag_path + ":colour"),
                          d = ros::CameraModelOf(*bag_plan.depth_info, bag_path + ":depth");
        const Intrinsics &a = c.intrinsics(), &b = d.intrinsics();
        if (a.fx != b.fx || a.fy != b.fy || a.cx != b.cx || a.cy != b.cy || a.width != b.width ||
            a.height != b.height) {
          throw InputError(bag_path,
                           "the colour and depth topics have different camera_info: they are "
                           "not registered, and one camera_info cannot make the rig (record "
                           "depth aligned to colour, or give --rig)");
        }
      }
      if (bag_plan.colour_info || bag_plan.depth_info) {
        from_dataset =
            ros::CameraModelOf(bag_plan.colour_info ? *bag_plan.colour_info : *bag_plan.depth_info,
                               bag_path + ":" + bag_plan.info_topic);
        have_dataset_model = true;
        rig_source = bag_path + ":" + bag_plan.info_topic;
      }
      depth_from_bag = depth_preset.empty() && model_path.empty() && bag_plan.depth_units_m > 0;
      auto& r = t.report()["results"];
      r["colour_topic"] = bag_plan.colour_topic;
      r["depth_topic"] = bag_plan.depth_topic;
      r["info_topic"] = bag_plan.info_topic;
      r["exposure_topic"] = bag_plan.exposure_topic;
      r["depth_units_topic"] = bag_plan.depth_units_topic;
      r["unpaired_depth"] = bag_plan.unpaired_depth;
      r["unpaired_colour"] = bag_plan.unpaired_colour;
      r["colour_without_exposure"] = bag_plan.colour_without_exposure;
      if (!bag_plan.exposure_topic.empty() && bag_plan.colour_without_exposure > 0) {
        t.Warn(std::to_string(bag_plan.colour_without_exposure) + " colour frame(s) have no '" +
               bag_options.exposure_key + "' in " + bag_plan.exposure_topic +
               ": their exposure is written as 1");
      }
    } else if (!nyu_dir.empty()) {
      const fs::path dir(nyu_dir);
      std::error_code ec;
      if (!fs::is_directory(dir, ec)) throw InputError(nyu_dir, "no such folder");
      std::vector<std::string> names;
      for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        names.push_back(it->path().filename().string());
      }
      const auto synced = capture::SyncNyuFrames(names, nyu_dir);
      if (synced.empty()) {
        throw InputError(nyu_dir, "holds no d-*.pgm depth frame with an r-*.ppm colour frame");
      }
      std::vector<std::string> used;
      for (const auto& f : synced) {
        ImportFrame frame{(dir / f.colour).string(), (dir / f.depth).string(),
                          f.depth_time_s - synced.front().depth_time_s, 1};
        frame.depth_format = "kinect-pgm-le";
        frames.push_back(frame);
        used.push_back(f.colour);
      }
      if (camera_preset.empty() && rig_path.empty()) camera_preset = "nyu";
      std::sort(used.begin(), used.end());
      size_t colour_files = 0;
      for (const std::string& n : names) colour_files += n.rfind("r-", 0) == 0 ? 1 : 0;
      t.report()["results"]["unpaired_colour"] =
          colour_files - static_cast<size_t>(std::unique(used.begin(), used.end()) - used.begin());
    } else if (!tum_dir.empty()) {
      const fs::path dir(tum_dir);
      std::error_code ec;
      if (!fs::is_directory(dir, ec)) throw InputError(tum_dir, "no such folder");
      const std::string rgb_txt = (dir / "rgb.txt").string(),
                        depth_txt = (dir / "depth.txt").string();
      inputs = {rgb_txt, depth_txt};
      const auto rgb = capture::ParseTumFileList(ReadFileBytes(rgb_txt, size_t{64} << 20), rgb_txt);
      const auto depth =
          capture::ParseTumFileList(ReadFileBytes(depth_txt, size_t{64} << 20), depth_txt);
      const auto pairs = capture::AssociateByTimestamp(depth, rgb, max_difference_s);
      if (pairs.empty()) {
        throw InputError(tum_dir, "no depth frame has a colour frame within --max-difference-s " +
                                      std::to_string(max_difference_s) + " s");
      }
      for (const auto& p : pairs) {
        frames.push_back({(dir / rgb[p.b].file).string(), (dir / depth[p.a].file).string(),
                          depth[p.a].timestamp_s - depth[pairs.front().a].timestamp_s, 1});
      }
      if (camera_preset.empty() && rig_path.empty()) camera_preset = TumPresetOfFolder(dir);
      if (depth_preset.empty() && model_path.empty()) depth_preset = "tum";
      t.report()["results"]["unpaired_depth"] = depth.size() - pairs.size();
      t.report()["results"]["unpaired_colour"] = rgb.size() - pairs.size();
    } else if (!redwood_dir.empty()) {
      const fs::path dir(redwood_dir);
      const fs::path match = dir / "rgbd.match";
      std::error_code ec;
      if (!fs::is_directory(dir, ec)) throw InputError(redwood_dir, "no such folder");
      if (fs::exists(match, ec)) {
        inputs.push_back(match.string());
        for (const auto& p : capture::ParseRgbdMatch(
                 ReadFileBytes(match.string(), size_t{64} << 20), match.string())) {
          frames.push_back({(dir / p.colour).string(), (dir / p.depth).string(), 0, 1});
        }
      } else {
        const auto colour = tool::ExpandInputs({(dir / "color").string()}, {".jpg", ".png"});
        const auto depth = tool::ExpandInputs({(dir / "depth").string()}, {".png"});
        if (colour.size() != depth.size()) {
          throw InputError(redwood_dir, std::to_string(colour.size()) + " colour and " +
                                            std::to_string(depth.size()) +
                                            " depth images, and no rgbd.match to pair them");
        }
        for (size_t i = 0; i < colour.size(); ++i) frames.push_back({colour[i], depth[i], 0, 1});
      }
      // The folder's camera JSON (Open3D's PinholeCameraIntrinsic), if one: the first by name.
      std::vector<fs::path> jsons;
      for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        std::error_code size_ec;
        if (it->path().extension() == ".json" && it->is_regular_file(size_ec) &&
            it->file_size(size_ec) < (size_t{1} << 20)) {
          jsons.push_back(it->path());
        }
      }
      std::sort(jsons.begin(), jsons.end());
      for (const fs::path& json : jsons) {
        if (!rig_path.empty() || !camera_preset.empty()) break;
        const std::string text = ReadFileBytes(json.string(), size_t{1} << 20);
        if (text.find("\"intrinsic_matrix\"") == std::string::npos) continue;
        from_dataset = ParseCameraModel(text, json.string(), CameraFormat::kOpen3d);
        have_dataset_model = true;
        rig_source = json.string();
        inputs.push_back(rig_source);
        break;
      }
    } else {
      std::vector<std::string> colour =
          tool::ExpandInputs(colour_args, tool::kColourImageExtensions);
      const std::vector<std::string> depth =
          tool::ExpandInputs(depth_args, {".png", ".pgm", ".tif", ".tiff"});
      std::vector<double> exposures;
      if (!exposures_text.empty() || !exposure_file.empty()) {
        const ImageExposures listed = ResolveImageExposures(colour, exposures_text, exposure_file);
        colour = listed.files;
        exposures = listed.exposures;
        if (!exposure_file.empty()) inputs.push_back(exposure_file);
      }
      if (colour.empty() && depth.empty()) {
        throw InputError("--colour",
                         "give --tum, --redwood, --nyu, --bag, or --colour and/or --depth images");
      }
      if (!colour.empty() && !depth.empty() && colour.size() != depth.size()) {
        throw InputError("--depth", std::to_string(colour.size()) + " colour and " +
                                        std::to_string(depth.size()) +
                                        " depth images: pairs are taken in order");
      }
      const size_t n = std::max(colour.size(), depth.size());
      for (size_t i = 0; i < n; ++i) {
        frames.push_back({i < colour.size() ? colour[i] : "", i < depth.size() ? depth[i] : "", 0,
                          exposures.empty() ? 1.0 : exposures[i]});
      }
    }
    for (const ImportFrame& f : frames) {
      if (!f.colour.empty()) inputs.push_back(f.colour);
      if (!f.depth.empty()) inputs.push_back(f.depth);
    }
    if (!rig_path.empty()) inputs.push_back(rig_path);
    if (!model_path.empty()) inputs.push_back(model_path);
    std::error_code ec;
    if (fs::exists(out, ec) && !fs::is_empty(out, ec)) {
      throw InputError(out, "exists and is not empty: import into a new folder");
    }
    for (const std::string& in : inputs) {
      if (!fs::exists(in, ec)) throw InputError(in, "no such file");
    }
    CheckCameraFolderName(camera, "--camera");

    // The rig: given, a preset, the data set's own camera, or nominal from the image size.
    Rig rig;
    const RgbdPreset* preset = nullptr;
    if (!rig_path.empty()) {
      rig = ReadRigYaml(rig_path);
      if (rig.Find(camera) < 0) {
        if (camera != "camera")
          throw InputError(rig_path, "has no camera '" + camera + "' (--camera)");
        camera = rig.cameras.front().name;
        CheckCameraFolderName(camera, rig_path, "cameras[0].name");
      }
      rig_source = rig_path;
    } else {
      CameraModel model = from_dataset;
      if (!camera_preset.empty()) {
        const RgbdPreset& p = FindRgbdPreset(camera_preset, "--camera-preset");
        model = CameraModel(p.intrinsics, p.distortion);
        preset = &p;
        rig_source = "preset " + camera_preset;
        if (depth_preset.empty() && model_path.empty() && !depth_from_bag) {
          depth_preset = p.depth_preset;
        }
      } else if (!have_dataset_model) {
        const std::string& first =
            !frames.front().colour.empty() ? frames.front().colour : frames.front().depth;
        const cv::Mat image = cv::imread(first, cv::IMREAD_UNCHANGED);
        if (image.empty()) throw InputError(first, "is not an image OpenCV reads");
        model = capture::NominalCameraModel(image.cols, image.rows, 0, 0);
        rig_source = "nominal (Kinect field of view at the image size)";
        t.Warn("no --rig or --camera-preset: a nominal, uncalibrated camera of " +
               std::to_string(image.cols) + "x" + std::to_string(image.rows) +
               " (Kinect field of view) is written to the rig");
      }
      rig = preset != nullptr ? PresetRig(camera, *preset) : RegisteredRig(camera, model);
    }
    // A preset's raw depth layout (NYU's little-endian PGM) for images linked as they are.
    if (preset != nullptr && bag_path.empty()) {
      for (ImportFrame& f : frames) f.depth_format = preset->depth_format;
    }
    DepthModel depth_model;
    if (!model_path.empty()) {
      depth_model = ReadDepthModelYaml(model_path);
    } else if (depth_from_bag) {
      // RealSense's depth units (metres per code; 0.001 is stored as a float).
      depth_model = DepthModel::MetricMillimetres();
      const double per_metre = 1.0 / bag_plan.depth_units_m;
      const double rounded = std::round(per_metre);
      depth_model.units_per_metre =
          std::abs(per_metre - rounded) <= 1e-4 * rounded ? rounded : per_metre;
    } else {
      depth_model = DepthModel::Preset(depth_preset.empty() ? "mm" : depth_preset, "--preset");
    }
    // The colour bit depth of the first colour image.
    int colour_bits = 8;
    for (const ImportFrame& f : frames) {
      if (!bag_path.empty()) break;  // a bag's images are known in the second pass
      if (f.colour.empty()) continue;
      const cv::Mat image = cv::imread(f.colour, cv::IMREAD_UNCHANGED);
      if (image.empty()) throw InputError(f.colour, "is not an image OpenCV reads");
      colour_bits = image.depth() == CV_16U ? 16 : 8;
      break;
    }

    const fs::path root(out), cam_dir = root / camera;
    // Both folders are the tool's: a failing run removes them (once the links are gone).
    t.DeclareIO(inputs, {}, {out, cam_dir.string()});
    std::vector<fs::path> made;  // links and copies, removed when the import fails
    try {
      tool::Progress progress(t, "importing", frames.size());
      if (!bag_path.empty()) {
        size_t written = 0;
        ReadBagImages(bag_path, bag_plan, [&](const BagImage& image) {
          const std::string name = FrameStem(static_cast<int64_t>(image.frame)) +
                                   (image.depth ? ".depth" : ".colour") +
                                   (image.encoded.empty() ? ".png" : image.extension);
          const fs::path target = cam_dir / name;
          made.push_back(target);
          if (image.encoded.empty()) {
            WriteImage(target.string(), image.image);
            if (!image.depth) colour_bits = image.image.depth() == CV_16U ? 16 : 8;
          } else {
            WriteFileAtomically(target.string(), image.encoded);
            if (!image.depth && image.extension == ".png") {
              const cv::Mat decoded = DecodeColourImage(image.encoded, target.string());
              colour_bits = decoded.depth() == CV_16U ? 16 : 8;
            }
          }
          (image.depth ? frames[image.frame].depth : frames[image.frame].colour) = name;
          progress.Step(++written / 2);
        });
      }
      for (size_t i = 0; i < frames.size(); ++i) {
        FrameInfo info;
        info.camera = camera;
        info.index = static_cast<int>(i);
        info.timestamp_s = frames[i].timestamp_s;
        info.colour_exposure_k = frames[i].exposure_k;
        info.colour_bits = colour_bits;
        info.depth_format = frames[i].depth_format;
        auto place = [&](const std::string& src, const std::string& suffix) {
          const std::string name =
              FrameStem(static_cast<int64_t>(i)) + suffix + tool::Extension(src);
          const fs::path target = cam_dir / name;
          made.push_back(target);  // before it exists: a half-copied file is removed too
          if (copy) {
            fs::copy_file(src, target, fs::copy_options::overwrite_existing);
          } else {
            fs::create_symlink(fs::absolute(src).lexically_normal(), target);
          }
          return name;
        };
        if (!bag_path.empty()) {
          info.exposure_time_s = bag_plan.frames[i].exposure_s;
          info.colour_file = frames[i].colour;
          info.depth_file = frames[i].depth;
        } else {
          if (!frames[i].colour.empty()) info.colour_file = place(frames[i].colour, ".colour");
          if (!frames[i].depth.empty()) info.depth_file = place(frames[i].depth, ".depth");
        }
        WriteFrameYaml((cam_dir / (FrameStem(static_cast<int64_t>(i)) + kFrameYamlSuffix)).string(),
                       info);
        if (bag_path.empty()) progress.Step(i + 1);
      }
      WriteRigYaml((root / "rig.yaml").string(), rig);
      WriteDepthModelYaml((root / "depth-model.yaml").string(), depth_model);
    } catch (...) {
      for (const fs::path& p : made) fs::remove(p, ec);
      throw;
    }
    t.report()["parameters"] = {{"camera", camera},
                                {"rig", rig_source},
                                {"depth_model", depth_model.Describe()},
                                {"copy", copy}};
    t.report()["results"]["frames"] = frames.size();
    t.Info(std::to_string(frames.size()) + " frame(s) of camera '" + camera + "' -> " +
           QuoteName(out));
  });
}

int main(int argc, char** argv) { return hdr3d::tool::Main(argc, argv, ToolMain); }
