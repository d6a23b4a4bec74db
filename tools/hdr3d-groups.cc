// hdr3d-groups: a capture folder -> its exposure groups, the plan the pipeline (examples/Makefile,
// examples/Snakefile) runs: which frames of which cameras are merged together. A group is one
// cycle of the exposure sequence, its size taken from --group-size, the recording's sequence or
// the frames' recorded exposures (lib/hdr3d/capture/exposure_groups.h, docs/pipeline.md).

#include <algorithm>
#include <filesystem>

#include "common/tool.h"
#include "hdr3d/capture/exposure_groups.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/capture_layout.h"

namespace {

using namespace hdr3d;

std::string GroupName(int64_t number) { return "g" + FrameStem(number); }

// A path as a Makefile word: make cannot quote white space, and these characters mean something
// in a prerequisite list or a variable value.
const std::string& MakeWord(const std::string& path, const std::string& source) {
  if (path.find_first_of(" \t\n\r$#:%\\*?[]=;|'\"`()") != std::string::npos) {
    throw InputError(source, "file name " + QuoteName(path) +
                                 " cannot be written into a Makefile (white space or one of "
                                 "$#:%\\*?[]=;|'\"`()); write a .json plan");
  }
  return path;
}

struct Planned {
  std::string name;
  const capture::ExposureGroup* group;
  // Per camera of the group: frame YAML, depth and colour paths relative to the capture.
  std::vector<std::vector<std::string>> yaml, depth, colour;
  std::vector<std::vector<double>> exposure_k;
};

}  // namespace

int main(int argc, char** argv) {
  tool::Tool t("hdr3d-groups",
               "Plan the pipeline of a capture folder (hdr3d-synth, hdr3d-capture): its cameras "
               "and exposure groups, the frames merged into one HDR depth map, radiance image and "
               "cloud. Group g holds frames g*S .. g*S+S-1 of every camera; the group size S is "
               "--group-size, else the recorded exposure sequence's length (recording.yaml: "
               "entries x hold), else the shortest period of the frames' recorded exposures. A "
               "dropped frame leaves a hole in its group (never shifts later groups): a group "
               "missing frames or cameras is planned with the frames present and counted in one "
               "warning line; a group with no frame at all is left out. Writes a Makefile "
               "fragment (.mk, for include) or JSON (.json).");
  std::string capture_dir, out;
  int group_size = 0;
  double tolerance = 1e-3;
  cli::App& app = t.app();
  app.add_option("--capture", capture_dir, "Capture folder (docs/capture-layout.md)")->required();
  app.add_option("--group-size", group_size,
                 "Frames per group (the exposures of one cycle); 0 = from the capture")
      ->capture_default_str()
      ->check(cli::Range(0, 1 << 20));
  app.add_option("--exposure-tolerance", tolerance,
                 "Exposures k within this relative difference are one setting when the period is "
                 "found from the frames")
      ->capture_default_str()
      ->check(cli::Range(0.0, 0.5));
  app.add_option("-o,--out", out,
                 "Output plan: .mk (a Makefile fragment) or .json; - = JSON on stdout; its "
                 "folder is created when missing")
      ->required();

  return t.Run(argc, argv, [&] {
    t.Stage("scan", capture_dir);
    const capture::CaptureFrames capture = capture::ReadCaptureFrames(capture_dir);
    // Declared once the capture is known to be one: the files read are the inputs, and the
    // plan's folder (the pipeline's OUT) is created when missing.
    const std::string folder = std::filesystem::path(out).parent_path().string();
    t.DeclareIO(capture.files_read, {out},
                out == "-" || folder.empty() || std::filesystem::exists(folder)
                    ? std::vector<std::string>{}
                    : std::vector<std::string>{folder});
    const std::string ext = tool::Extension(out);
    if (out != "-" && ext != ".json" && ext != ".mk") {
      throw InputError(out, "unknown plan type (expected .mk or .json)");
    }
    const bool make = ext == ".mk";
    std::vector<capture::CameraExposures> exposures;
    for (const auto& c : capture.cameras) {
      capture::CameraExposures e{c.name, {}, {}};
      for (const FrameInfo& f : c.frames) {
        e.numbers.push_back(f.index);
        e.exposure_k.push_back(f.colour_exposure_k);
      }
      exposures.push_back(std::move(e));
    }
    capture::ExposureGroupOptions options;
    options.group_size = group_size;
    options.recorded_cycle = capture.recorded_cycle;
    options.exposure_tolerance = tolerance;
    t.Stage("group", capture_dir);
    const capture::ExposureGrouping grouping =
        capture::FormExposureGroups(exposures, options, capture_dir);

    auto camera_of = [&](const std::string& name) {
      for (size_t c = 0; c < capture.cameras.size(); ++c) {
        if (capture.cameras[c].name == name) return c;
      }
      throw RuntimeError(name, "camera not scanned (a bug)");
    };
    std::vector<Planned> plan;
    std::vector<std::string> incomplete;
    for (const capture::ExposureGroup& g : grouping.groups) {
      Planned p{GroupName(g.number), &g, {}, {}, {}, {}};
      for (size_t i = 0; i < g.cameras.size(); ++i) {
        const size_t c = camera_of(g.cameras[i]);
        const auto& cam = capture.cameras[c];
        p.yaml.emplace_back();
        p.depth.emplace_back();
        p.colour.emplace_back();
        p.exposure_k.emplace_back();
        for (int64_t n : g.frames[i]) {
          // The frame's position in its camera's list (numbers are increasing).
          const std::vector<int64_t>& numbers = exposures[c].numbers;
          const size_t k =
              size_t(std::lower_bound(numbers.begin(), numbers.end(), n) - numbers.begin());
          const FrameInfo& f = cam.frames[k];
          const std::string source = (std::filesystem::path(capture_dir) / cam.yaml[k]).string();
          if (f.depth_file.empty() || f.colour_file.empty()) {
            throw InputError(source, f.depth_file.empty() ? "depth_file" : "colour_file",
                             "none: the pipeline merges frames with depth and colour (a "
                             "checkerboard or Wyckoff capture is an input of hdr3d-calibrate or "
                             "hdr3d-estimate-response)");
          }
          p.yaml.back().push_back(cam.yaml[k]);
          p.depth.back().push_back(cam.name + "/" + f.depth_file);
          p.colour.back().push_back(cam.name + "/" + f.colour_file);
          p.exposure_k.back().push_back(f.colour_exposure_k);
        }
      }
      if (!g.complete) {
        std::string what;
        for (const std::string& name : grouping.cameras) {
          const auto it = std::find(g.cameras.begin(), g.cameras.end(), name);
          if (it == g.cameras.end()) {
            what += (what.empty() ? "" : ", ") + std::string("no ") + name;
          } else if (int(g.frames[size_t(it - g.cameras.begin())].size()) != grouping.group_size) {
            what += (what.empty() ? "" : ", ") + name + " has " +
                    std::to_string(g.frames[size_t(it - g.cameras.begin())].size()) + " of " +
                    std::to_string(grouping.group_size) + " frames";
          }
        }
        incomplete.push_back(p.name + " (" + what + ")");
      }
      plan.push_back(std::move(p));
    }

    std::string text;
    if (make) {
      auto words = [&](const std::vector<std::string>& list, const std::string& source) {
        std::string s;
        for (const std::string& w : list) s += " " + MakeWord(w, source);
        return s;
      };
      text = "# hdr3d-groups plan of " + EscapeControls(capture_dir) +
             " (docs/pipeline.md): rewritten by every run, do not edit\n";
      text += "HDR3D_GROUP_SIZE := " + std::to_string(grouping.group_size) + "\n";
      text += "HDR3D_GROUP_SIZE_FROM := " + grouping.size_from + "\n";
      text += "HDR3D_CAMERAS :=" + words(grouping.cameras, capture_dir) + "\n";
      std::vector<std::string> names, incomplete_names;
      for (const Planned& p : plan) {
        names.push_back(p.name);
        if (!p.group->complete) incomplete_names.push_back(p.name);
      }
      text += "HDR3D_GROUPS :=" + words(names, capture_dir) + "\n";
      text += "HDR3D_INCOMPLETE :=" + words(incomplete_names, capture_dir) + "\n";
      for (const Planned& p : plan) {
        text += p.name + "_CAMERAS :=" + words(p.group->cameras, capture_dir) + "\n";
        for (size_t i = 0; i < p.group->cameras.size(); ++i) {
          const std::string prefix = p.name + "_" + p.group->cameras[i];
          text += prefix + "_FRAMES :=" + words(p.yaml[i], capture_dir) + "\n";
          text += prefix + "_DEPTH :=" + words(p.depth[i], capture_dir) + "\n";
          text += prefix + "_COLOUR :=" + words(p.colour[i], capture_dir) + "\n";
        }
      }
    } else {
      nlohmann::json j;
      j["format"] = "hdr3d-groups";
      j["version"] = 1;
      j["capture"] = capture_dir;
      j["group_size"] = grouping.group_size;
      j["group_size_from"] = grouping.size_from;
      j["cameras"] = grouping.cameras;
      j["groups"] = nlohmann::json::array();
      j["incomplete"] = nlohmann::json::array();
      for (const Planned& p : plan) {
        nlohmann::json g;
        g["name"] = p.name;
        g["number"] = p.group->number;
        g["complete"] = p.group->complete;
        g["cameras"] = p.group->cameras;
        nlohmann::json frames = nlohmann::json::object();
        for (size_t i = 0; i < p.group->cameras.size(); ++i) {
          frames[p.group->cameras[i]] = {{"frames", p.yaml[i]},
                                         {"depth", p.depth[i]},
                                         {"colour", p.colour[i]},
                                         {"exposure_k", p.exposure_k[i]}};
        }
        g["frames"] = frames;
        j["groups"].push_back(g);
        if (!p.group->complete) j["incomplete"].push_back(p.name);
      }
      j["empty_groups"] = grouping.empty_groups;
      text = j.dump(1) + "\n";
    }
    t.Stage("write", out);
    WriteFileAtomically(out, text);

    if (!incomplete.empty()) {
      std::string list;
      for (size_t i = 0; i < incomplete.size() && i < 4; ++i)
        list += (i ? ", " : "") + incomplete[i];
      if (incomplete.size() > 4) list += ", ...";
      t.Warn(QuoteName(capture_dir) + ": " + std::to_string(incomplete.size()) + " of " +
             std::to_string(plan.size()) +
             " group(s) incomplete, planned with the frames present: " + list);
    }
    if (grouping.empty_groups > 0) {
      t.Warn(QuoteName(capture_dir) + ": " + std::to_string(grouping.empty_groups) +
             " group(s) with no frame at all left out");
    }
    nlohmann::json& r = t.report()["results"];
    r["group_size"] = grouping.group_size;
    r["group_size_from"] = grouping.size_from;
    r["cameras"] = grouping.cameras;
    r["groups"] = plan.size();
    r["incomplete_groups"] = incomplete.size();
    r["empty_groups"] = grouping.empty_groups;
    nlohmann::json& par = t.report()["parameters"];
    par["group_size"] = group_size;
    par["exposure_tolerance"] = tolerance;
    par["format"] = make ? "make" : "json";
  });
}
