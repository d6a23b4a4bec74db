// The in-process reference of bench/pipeline (issue 23): the whole chain of examples/Makefile
// over every group of a capture in one process, with the tools' default options, reading the same
// frames and writing the same final outputs (merged.ply and the render's four files) but no
// intermediate file: what a program calling the library would do. bench/pipeline checks that its
// outputs are byte-identical to the pipeline's (so both did the same work) and compares their
// CPU time.
//
//   hdr3d_inprocess_chain PLAN.json CAPTURE RIG RESPONSE DEPTH_MODEL VIEW OUT
//
// PLAN.json is hdr3d-groups' plan of CAPTURE. Writes OUT/gNNNNNN/{merged.ply, view.png, view.exr,
// view-depth.exr, view-coverage.png}. A benchmark program, not a tool: errors are one line and
// exit 1.

#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "hdr3d/cloud/backproject.h"
#include "hdr3d/cloud/merge_pipeline.h"
#include "hdr3d/cloud/point_cloud7.h"
#include "hdr3d/core/error.h"
#include "hdr3d/depth/depth_map.h"
#include "hdr3d/depth/merge_depth.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/frame_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/yaml_io.h"
#include "hdr3d/photometric/merge_radiance.h"
#include "hdr3d/photometric/tonemap.h"
#include "hdr3d/render/render.h"

namespace fs = std::filesystem;
using namespace hdr3d;

int main(int argc, char** argv) {
  if (argc != 8) {
    std::cerr << "usage: hdr3d_inprocess_chain PLAN.json CAPTURE RIG RESPONSE DEPTH_MODEL VIEW "
                 "OUT\n";
    return 2;
  }
  try {
    cv::setNumThreads(1);  // as the pipeline's THREADS=1: make -j gives the parallelism
    const nlohmann::json plan = nlohmann::json::parse(ReadFileBytes(argv[1]));
    const fs::path capture = argv[2];
    const Rig rig = ReadRigYaml(argv[3]);
    const Response response = ReadResponseYaml(argv[4]);
    const DepthModel model = ReadDepthModelYaml(argv[5]);
    const VirtualCamera view = ReadVirtualCameraYaml(argv[6]);
    const fs::path out = argv[7];

    // The tools' defaults (hdr3d-merge-depth, -merge-image, -backproject, -merge-cloud, -render).
    MergeDepthOptions depth_options;
    depth_options.rule = MergeDepthOptions::Rule::kCertaintyWeighted;
    depth_options.consistency_sigmas = 3.0;
    depth_options.disparity_sigma_codes = 0.5;
    MergeRadianceOptions radiance_options;
    radiance_options.weighting = MergeRadianceOptions::Weighting::kNoiseOptimal;
    BackProjectOptions bp;
    bp.z_min_m = 0;
    bp.z_max_m = 1e30;
    MergePipelineOptions merge_options;
    merge_options.merge.depth_model = model;
    merge_options.merge.association = MergeCloudOptions::Association::kKdTree;
    merge_options.method = MergePipelineOptions::Method::kFuse;
    merge_options.fuse.flying = FuseCloudsOptions::Flying::kDownweight;
    const RenderOptions render_options;
    std::vector<PixelRays> rays;
    for (const RigCamera& c : rig.cameras) rays.emplace_back(c.depth);

    for (const auto& group : plan.at("groups")) {
      const std::vector<std::string> cameras = group.at("cameras");
      const fs::path dir = out / group.at("name").get<std::string>();
      fs::create_directories(dir);
      std::vector<DepthMap> depth(cameras.size());
      std::vector<RadianceImage> radiance(cameras.size());
      std::vector<int> index(cameras.size());
      for (size_t c = 0; c < cameras.size(); ++c) {
        index[c] = rig.Find(cameras[c]);
        if (index[c] < 0) throw InputError(argv[3], "no camera " + cameras[c]);
        const auto& frames = group.at("frames").at(cameras[c]);
        std::vector<DepthMap> maps;
        for (const std::string f : frames.at("depth")) {
          maps.push_back(DecodeDepth(
              ReadRawDepthImage((capture / f).string(), ParseDepthImageFormat("png16", "")),
              model));
        }
        depth[c] = MergeDepth(maps, model, depth_options);
        std::vector<cv::Mat> images;
        std::vector<double> exposures;
        for (const std::string f : frames.at("frames")) {
          const FrameInfo info = ReadFrameYaml((capture / f).string());
          images.push_back(
              ReadColourImage(((capture / f).parent_path() / info.colour_file).string()));
          exposures.push_back(info.colour_exposure_k);
        }
        radiance[c] = MergeRadiance(images, exposures, response, radiance_options);
      }
      std::vector<ColourSource> sources;
      for (size_t c = 0; c < cameras.size(); ++c) {
        const RigCamera& rc = rig.cameras[size_t(index[c])];
        sources.push_back({&radiance[c], 1, &rc.colour, rc.ref_from_colour().Inverse()});
      }
      std::vector<PointCloud7> clouds(cameras.size());
      for (size_t c = 0; c < cameras.size(); ++c) {
        const RigCamera& rc = rig.cameras[size_t(index[c])];
        BackProjectColoured(depth[c], rays[size_t(index[c])], rc.ref_from_depth,
                            static_cast<uint16_t>(index[c]), bp, sources, ColourOptions{},
                            &clouds[c]);
        AssignDisplayColours(&clouds[c],
                             DisplayColours::kCamera);  // as written by hdr3d-backproject
      }
      PointCloud7 merged;
      if (clouds.size() == 1) {
        merged = std::move(clouds[0]);
      } else {
        merged = RunMergePipeline(std::move(clouds), &rig, {}, merge_options).merged;
        AssignDisplayColours(&merged, DisplayColours::kCamera);
      }
      WritePly((dir / "merged.ply").string(), merged, PlyEncoding::kBinaryLittleEndian);
      const RenderResult r = RenderCloud(merged, view, &rig, render_options);
      WriteImage((dir / "view.png").string(), Tonemap(r.radiance, 0.18));
      WriteRadianceExr((dir / "view.exr").string(), r.radiance);
      WriteDepthExr((dir / "view-depth.exr").string(), r.depth);
      WriteImage((dir / "view-coverage.png").string(), r.coverage);
    }
  } catch (const std::exception& e) {
    std::cerr << "hdr3d_inprocess_chain: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
