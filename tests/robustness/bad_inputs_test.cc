// The bad-input corpus against every tool's command line (docs/robustness.md): missing,
// unreadable, empty, truncated and wrong-magic files, directories where files are expected,
// mismatched image sizes and rigs, bad exposures, an output equal to an input, a missing or
// read-only output folder and a full disk. Every case must (1) exit 2 for bad input or 1 for a
// runtime failure, (2) print exactly one line on stderr naming the file and the reason,
// (3) leave no output file (nor a temporary beside it), (4) leave every input unchanged.
//
// The good inputs are made once per test process by hdr3d-synth (a tiny rig, so it is quick);
// the bad ones are derived from them. To add a case, add a row to the tool's table below.

#include <gtest/gtest.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/yaml_io.h"
#include "test_util.h"

namespace hdr3d {
namespace {

namespace fs = std::filesystem;
using test::Lines;

const std::string kExamples = std::string(HDR3D_SOURCE_DIR) + "/examples";

// What a case needs beyond the corpus; a case whose need is unmet is skipped, and said so.
enum class Need { kNone, kUnreadable, kReadOnlyFolder, kFullDisk };

struct Case {
  std::string args;    // after the tool name; {G} good inputs, {B} bad inputs, {O} output folder,
                       // {RO} a read-only folder, {FULL} a full file system
  int exit_code;       // 2 bad input, 1 runtime failure
  std::string names;   // what the error line must name (usually the offending file)
  std::string reason;  // a fragment of the reason
  Need need = Need::kNone;
};

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  for (size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) {
    s.replace(at, from.size(), to);
  }
  return s;
}

// FNV-1a of a file's bytes (to see that inputs are unchanged).
uint64_t Checksum(const fs::path& p) {
  const std::string bytes = test::ReadText(p.string());
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
  return h;
}

// Every entry under `root` with a checksum for regular files (and permissions, which a tool must
// not change either); `files_only`: regular files alone (an output folder that a tool created
// and left empty is no output).
std::map<std::string, std::string> Snapshot(const fs::path& root, bool files_only = false) {
  std::map<std::string, std::string> out;
  std::error_code ec;
  if (!fs::exists(root, ec)) return out;
  for (auto it = fs::recursive_directory_iterator(root, ec); it != fs::end(it); it.increment(ec)) {
    const fs::path& p = it->path();
    struct stat st {};
    if (::lstat(p.c_str(), &st) != 0 || (files_only && !S_ISREG(st.st_mode))) continue;
    std::string value = std::to_string(st.st_mode);
    // Unreadable files are compared by size and time (reading them is what is refused).
    if (S_ISREG(st.st_mode)) {
      value += (st.st_mode & S_IRUSR) != 0 && ::access(p.c_str(), R_OK) == 0
                   ? " " + std::to_string(Checksum(p))
                   : " " + std::to_string(st.st_size) + "@" + std::to_string(st.st_mtime);
    }
    out[p.string()] = value;
  }
  return out;
}

// The corpus of good and bad inputs, made once per process.
class Corpus {
 public:
  static Corpus& Get() {
    static Corpus corpus;
    return corpus;
  }
  const fs::path& root() const { return root_; }
  std::string good() const { return (root_ / "good").string(); }
  std::string bad() const { return (root_ / "bad").string(); }
  const std::string& ro() const { return ro_; }
  const std::string& full() const { return full_; }
  const std::string& setup_error() const { return setup_error_; }
  // Why a need cannot be met here ("" = it can).
  std::string Unmet(Need need) const {
    switch (need) {
      case Need::kNone:
        return "";
      case Need::kUnreadable:
        return unreadable_prefix_ok_ ? "" : unreadable_why_;
      case Need::kReadOnlyFolder:
        return ro_.empty() ? mount_why_ : "";
      case Need::kFullDisk:
        return full_.empty() ? mount_why_ : "";
    }
    return "";
  }
  // What to put before a tool to run it as a user that file permissions apply to.
  const std::string& unprivileged_prefix() const { return unprivileged_prefix_; }

  ~Corpus() {
    for (const std::string& m : mounts_) ::umount2(m.c_str(), MNT_DETACH);
    std::error_code ec;
    fs::permissions(root_, fs::perms::all, fs::perm_options::add, ec);
    for (auto it = fs::recursive_directory_iterator(root_, ec); it != fs::end(it);
         it.increment(ec)) {
      fs::permissions(it->path(), fs::perms::owner_all, fs::perm_options::add, ec);
    }
    fs::remove_all(root_, ec);
  }

 private:
  Corpus() : root_(fs::temp_directory_path() / ("hdr3d-bad-inputs-" + std::to_string(getpid()))) {
    try {
      Make();
    } catch (const std::exception& e) {
      setup_error_ = e.what();
    }
  }

  void Run(const std::string& cmd) {
    const std::string full = cmd + " >" + (root_ / "setup.log").string() + " 2>&1";
    if (std::system(full.c_str()) != 0) {
      throw std::runtime_error("setup failed: " + cmd + "\n" +
                               test::ReadText((root_ / "setup.log").string()));
    }
  }

  void Make() {
    fs::remove_all(root_);
    const fs::path g = root_ / "good", b = root_ / "bad";
    fs::create_directories(g);
    fs::create_directories(b / "frames");
    // A tiny two-camera rig (64 x 48 sensors): the example rig with its intrinsics scaled by 0.1.
    Rig rig = ReadRigYaml(kExamples + "/rig-two-kinects.yaml");
    auto shrink = [](CameraModel* m, int w, int h) {
      Intrinsics k = m->intrinsics();
      const double s = static_cast<double>(w) / k.width;
      k.fx *= s, k.fy *= s, k.cx = (k.cx + 0.5) * s - 0.5, k.cy = (k.cy + 0.5) * s - 0.5;
      k.skew *= s, k.width = w, k.height = h;
      *m = CameraModel(k, m->distortion());
    };
    for (RigCamera& c : rig.cameras) {
      shrink(&c.colour, 64, 48);
      shrink(&c.depth, 64, 48);
    }
    WriteRigYaml((g / "rig.yaml").string(), rig);
    Rig other = rig;  // the same rig but with 80 x 60 depth sensors: mismatched with the data
    for (RigCamera& c : other.cameras) shrink(&c.depth, 80, 60);
    WriteRigYaml((b / "rig-80x60.yaml").string(), other);

    const std::string tools = HDR3D_TOOLS_DIR;
    Run(tools + "/hdr3d-synth --scene " + kExamples + "/scenes/bulb-room.yaml --rig " +
        (g / "rig.yaml").string() + " --exposures 1,0.25 --frames 2 --supersampling 1 -o " +
        (g / "cap").string());
    Run(tools + "/hdr3d-synth --scene " + kExamples + "/scenes/wyckoff-chart.yaml --rig " +
        (g / "rig.yaml").string() +
        " --mode wyckoff --exposures 0.125,0.25,0.5,1 --supersampling 1 --no-gt -o " +
        (g / "wy").string());
    const fs::path k0 = g / "cap/kinect0";
    fs::copy_file(g / "cap/gt/kinect0.depth.exr", g / "depth.exr");
    // Pose lists for merge-depth --poses: one pose per input, and one too many.
    std::ofstream(g / "poses.txt") << "0 0 0 0 0 0 0 1\n1 0.01 0 0 0 0 0 1\n";
    std::ofstream(g / "poses-3.txt") << "0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n2 0 0 0 0 0 0 1\n";
    // Labelled with the times of cap's two frames (30 FPS).
    std::ofstream(g / "poses-frames.txt") << "0 0 0 0 0 0 0 1\n0.033333 0.01 0 0 0 0 0 1\n";
    fs::copy_file(g / "cap/gt/kinect0.radiance.exr", g / "radiance.exr");
    fs::copy_file(g / "cap/gt/points.ply", g / "cloud.ply");
    test::WriteText((g / "cloud.pcd").string(),
                    "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\n"
                    "HEIGHT 1\nPOINTS 2\nDATA ascii\n0 0 1\n0.1 0 1.5\n");
    test::WriteText((g / "exposures.txt").string(), "0.125\n0.25\n0.5\n1\n");
    // Smaller images and maps than the rig's (mismatched sizes).
    cv::imwrite((g / "small.depth.png").string(), cv::Mat1w(24, 32, 1200));
    cv::imwrite((g / "small.colour.png").string(), cv::Mat3b(24, 32, cv::Vec3b(90, 90, 90)));
    DepthMap small;
    small.depth_m = cv::Mat1f(24, 32, 1.5f);
    small.certainty = cv::Mat1f(24, 32, 1.0f);
    WriteDepthExr((g / "small.depth.exr").string(), small);

    // --- bad inputs ---
    for (const char* ext : {"yaml", "png", "exr", "ply", "pcd", "txt"}) {
      test::WriteText((b / (std::string("empty.") + ext)).string(), "");
      fs::create_directories(b / (std::string("dir.") + ext));
    }
    auto truncate = [&](const fs::path& from, const std::string& to) {
      const std::string bytes = test::ReadText(from.string());
      test::WriteText((b / to).string(), bytes.substr(0, bytes.size() / 2));
    };
    truncate(g / "depth.exr", "truncated.exr");
    truncate(g / "radiance.exr", "truncated.radiance.exr");
    truncate(g / "cloud.ply", "truncated.ply");
    truncate(k0 / "000000.colour.png", "truncated.png");
    truncate(k0 / "000000.depth.png", "truncated.depth.png");
    truncate(g / "rig.yaml", "truncated.yaml");
    cv::imwrite((b / "whole.jpg").string(), cv::imread((k0 / "000000.colour.png").string()));
    cv::imwrite((b / "whole.pgm").string(),
                cv::imread((k0 / "000000.depth.png").string(), cv::IMREAD_UNCHANGED));
    truncate(b / "whole.jpg", "truncated.jpg");
    truncate(b / "whole.pgm", "truncated.pgm");
    fs::remove(b / "whole.jpg");
    fs::remove(b / "whole.pgm");
    test::WriteText((b / "magic.exr").string(),
                    test::ReadText((k0 / "000000.colour.png").string()));
    test::WriteText((b / "magic.png").string(), "P9 this is not an image\n");
    test::WriteText((b / "magic.ply").string(), "plx\nformat ascii 1.0\nend_header\n");
    test::WriteText((b / "magic.pcd").string(), "this is not a PCD file\n");
    test::WriteText((b / "magic.yaml").string(), "%YAML:1.0\n---\nformat: not-hdr3d\nversion: 1\n");
    for (const char* f : {"rig.yaml", "depth.exr", "cloud.ply"}) {
      fs::copy_file(g / f,
                    b / (std::string("unreadable.") + fs::path(f).extension().string().substr(1)));
    }
    fs::copy_file(k0 / "000000.colour.png", b / "unreadable.png");
    for (const char* f :
         {"unreadable.yaml", "unreadable.exr", "unreadable.ply", "unreadable.png"}) {
      fs::permissions(b / f, fs::perms::none);
    }
    // Frames with bad exposures (beside a copy of their colour image).
    const std::string frame = test::ReadText((k0 / "000000.yaml").string());
    fs::copy_file(k0 / "000000.colour.png", b / "frames/000000.colour.png");
    const size_t at = frame.find("exposure_k: ");
    const size_t end = frame.find('\n', at);
    for (const auto& [name, value] :
         std::map<std::string, std::string>{{"zero", "0."}, {"negative", "-1."}, {"nan", ".Nan"}}) {
      test::WriteText((b / ("frames/" + name + ".yaml")).string(),
                      frame.substr(0, at) + "exposure_k: " + value + frame.substr(end));
    }
    test::WriteText((b / "exposures-zero.txt").string(), "0.125\n0.25\n0\n1\n");
    test::WriteText((b / "model-v9.yaml").string(),
                    "%YAML:1.0\n---\nformat: hdr3d-depth-model\nversion: 9\n");
    // A scene with a sphere of negative radius.
    test::WriteText((b / "scene-negative-radius.yaml").string(),
                    "%YAML:1.0\n---\nformat: hdr3d-scene\nversion: 1\nmaterials:\n"
                    "  - { name: grey }\nobjects:\n"
                    "  - { shape: sphere, material: grey, centre: [ 0, 0, 2 ], radius_m: -1 }\n");

    // Folders and files are readable by the unprivileged user the unreadable cases run as.
    fs::permissions(root_, fs::perms::all, fs::perm_options::add);

    // Unreadable files: root reads anything, so those cases run as 'nobody' when root.
    if (::geteuid() != 0) {
      unreadable_prefix_ok_ = true;
    } else if (std::system("setpriv --reuid=65534 --regid=65534 --clear-groups true "
                           ">/dev/null 2>&1") == 0) {
      unprivileged_prefix_ = "setpriv --reuid=65534 --regid=65534 --clear-groups ";
      unreadable_prefix_ok_ = true;
    } else {
      unreadable_why_ = "running as root without setpriv (root reads files of mode 000)";
    }

    // A read-only file system and a full one (small tmpfs mounts), where permitted.
    const fs::path ro = root_ / "ro", full = root_ / "full";
    fs::create_directories(ro);
    fs::create_directories(full);
    if (::mount("tmpfs", ro.c_str(), "tmpfs", MS_RDONLY, "size=64k") != 0) {
      mount_why_ = std::string("cannot mount a tmpfs (") + std::strerror(errno) + ")";
      return;
    }
    mounts_.push_back(ro.string());
    ro_ = ro.string();
    if (::mount("tmpfs", full.c_str(), "tmpfs", 0, "size=64k,mode=1777") != 0) {
      mount_why_ = std::string("cannot mount a tmpfs (") + std::strerror(errno) + ")";
      return;
    }
    mounts_.push_back(full.string());
    // Fill it up: any write beyond this fails with ENOSPC.
    if (FILE* f = std::fopen((full / "filler").c_str(), "wb")) {
      std::vector<char> block(4096, 'x');
      while (std::fwrite(block.data(), 1, block.size(), f) == block.size()) {
      }
      std::fclose(f);
      full_ = full.string();
    }
  }

  fs::path root_;
  std::string ro_, full_, setup_error_, mount_why_, unreadable_why_, unprivileged_prefix_;
  bool unreadable_prefix_ok_ = false;
  std::vector<std::string> mounts_;
};

struct Run {
  int exit_code;
  std::string err;
};

Run RunCase(const std::string& tool, const std::string& args, const fs::path& scratch,
            const std::string& prefix) {
  const std::string err = (scratch / "stderr").string(), out = (scratch / "stdout").string();
  const std::string cmd = prefix + std::string(HDR3D_TOOLS_DIR) + "/" + tool + " " + args + " >" +
                          out + " 2>" + err + " </dev/null";
  const int status = std::system(cmd.c_str());
  Run r{WIFEXITED(status) ? WEXITSTATUS(status) : -1, test::ReadText(err)};
  fs::remove(err);
  fs::remove(out);
  return r;
}

// Runs every case of `tool` and checks the four properties.
void Check(const std::string& tool, const std::vector<Case>& cases) {
  Corpus& corpus = Corpus::Get();
  ASSERT_EQ(corpus.setup_error(), "");
  const fs::path scratch = corpus.root() / ("case-" + tool);
  int skipped = 0;
  std::string skipped_why;
  for (const Case& c : cases) {
    const std::string unmet = corpus.Unmet(c.need);
    if (!unmet.empty()) {
      ++skipped;
      skipped_why = unmet;
      continue;
    }
    fs::remove_all(scratch);
    fs::create_directories(scratch / "out");
    fs::permissions(scratch, fs::perms::all, fs::perm_options::add);
    fs::permissions(scratch / "out", fs::perms::all, fs::perm_options::add);
    auto expand = [&](std::string s) {
      s = Replace(s, "{G}", corpus.good());
      s = Replace(s, "{B}", corpus.bad());
      s = Replace(s, "{O}", (scratch / "out").string());
      s = Replace(s, "{RO}", corpus.ro());
      s = Replace(s, "{FULL}", corpus.full());
      return s;
    };
    const std::string args = expand(c.args), names = expand(c.names), reason = expand(c.reason);
    const auto before = Snapshot(corpus.root() / "good");
    const auto before_bad = Snapshot(corpus.root() / "bad");
    const auto before_ro = Snapshot(corpus.ro(), true), before_full = Snapshot(corpus.full(), true);
    const Run r = RunCase(tool, args, scratch,
                          c.need == Need::kUnreadable ? corpus.unprivileged_prefix() : "");
    const std::string what = tool + " " + args + "\nstderr: " + r.err;
    EXPECT_EQ(r.exit_code, c.exit_code) << what;
    EXPECT_EQ(Lines(r.err), 1) << what;
    EXPECT_EQ(r.err.rfind(tool + ": ", 0), 0u) << what;
    EXPECT_NE(r.err.find(names), std::string::npos) << "does not name " << names << "\n" << what;
    EXPECT_NE(r.err.find(reason), std::string::npos) << "no '" << reason << "'\n" << what;
    std::vector<std::string> left;
    for (const auto& e : fs::recursive_directory_iterator(scratch / "out")) {
      if (!e.is_directory()) left.push_back(e.path().string());
    }
    EXPECT_TRUE(left.empty()) << "left behind: " << left.front() << "\n" << what;
    EXPECT_EQ(Snapshot(corpus.root() / "good"), before) << "good inputs changed\n" << what;
    EXPECT_EQ(Snapshot(corpus.root() / "bad"), before_bad) << "bad inputs changed\n" << what;
    EXPECT_EQ(Snapshot(corpus.ro(), true), before_ro) << what;
    EXPECT_EQ(Snapshot(corpus.full(), true), before_full) << "left behind on the full disk\n"
                                                          << what;
  }
  fs::remove_all(scratch);
  if (skipped > 0) {
    std::cout << "[ SKIPPED  ] " << skipped << " of " << cases.size() << " " << tool
              << " cases: " << skipped_why << "\n";
  }
}

// --- the tables --------------------------------------------------------------------------------

// Files every reader must refuse, by kind: {file, reason}.
struct BadFile {
  std::string file, reason;
  Need need = Need::kNone;
};
const std::vector<BadFile> kBadImages = {
    {"{B}/missing.png", "no such file"}, {"{B}/empty.png", "empty"},
    {"{B}/truncated.png", "decode"},     {"{B}/truncated.jpg", "truncated JPEG"},
    {"{B}/truncated.pgm", "truncated"},  {"{B}/magic.png", "decode"},
    {"{B}/dir.png", "directory"},        {"{B}/unreadable.png", "cannot open", Need::kUnreadable},
};
const std::vector<BadFile> kBadExrs = {
    {"{B}/missing.exr", "no such file"}, {"{B}/empty.exr", "not an OpenEXR file"},
    {"{B}/truncated.exr", "truncated"},  {"{B}/magic.exr", "not an OpenEXR file"},
    {"{B}/dir.exr", "directory"},        {"{B}/unreadable.exr", "cannot open", Need::kUnreadable},
};
const std::vector<BadFile> kBadPlys = {
    {"{B}/missing.ply", "no such file"}, {"{B}/empty.ply", "not a PLY file"},
    {"{B}/truncated.ply", "truncated"},  {"{B}/magic.ply", "not a PLY file"},
    {"{B}/dir.ply", "directory"},        {"{B}/unreadable.ply", "cannot open", Need::kUnreadable},
};
const std::vector<BadFile> kBadRigs = {
    {"{B}/missing.yaml", "no such file"},
    {"{B}/empty.yaml", "YAML"},
    {"{B}/truncated.yaml", "{B}/truncated.yaml"},
    {"{B}/magic.yaml", "format"},
    {"{B}/dir.yaml", "directory"},
    {"{B}/unreadable.yaml", "cannot open", Need::kUnreadable},
};

// Adds one case per bad file, with the file substituted for {BAD} in `args`.
void AddBad(std::vector<Case>* cases, const std::vector<BadFile>& files, const std::string& args) {
  for (const BadFile& f : files) {
    cases->push_back({Replace(args, "{BAD}", f.file), 2, f.file, f.reason, f.need});
  }
}

// Output folder missing, read-only, full: exit 1 naming the output.
void AddOutputFailures(std::vector<Case>* cases, const std::string& args, const std::string& name,
                       bool full_disk = true) {
  cases->push_back({Replace(args, "{OUT}", "{O}/no/such/folder/" + name), 1,
                    "{O}/no/such/folder/" + name, "does not exist"});
  cases->push_back({Replace(args, "{OUT}", "{RO}/" + name), 1, "{RO}/" + name, "not writable",
                    Need::kReadOnlyFolder});
  if (full_disk) {
    cases->push_back(
        {Replace(args, "{OUT}", "{FULL}/" + name), 1, "{FULL}/" + name, "", Need::kFullDisk});
  }
}

const std::string kCap = "{G}/cap";
const std::string kK0 = "{G}/cap/kinect0";

TEST(BadInputs, ConvertDepth) {
  std::vector<Case> cases;
  AddBad(&cases, kBadImages, "{BAD} -o {O}/out.exr");
  cases.push_back(
      {"{B}/truncated.depth.png -o {O}/out.exr", 2, "{B}/truncated.depth.png", "decode"});
  cases.push_back(
      {kK0 + "/000000.colour.png -o {O}/out.exr", 2, kK0 + "/000000.colour.png", "16-bit"});
  AddBad(&cases, kBadRigs, kK0 + "/000000.depth.png --depth-model {BAD} -o {O}/out.exr");
  cases.push_back({kK0 + "/000000.depth.png --depth-model {B}/model-v9.yaml -o {O}/out.exr", 2,
                   "{B}/model-v9.yaml", "unknown format version 9"});
  cases.push_back({kK0 + "/000000.depth.png -o " + kK0 + "/000000.depth.png", 2,
                   kK0 + "/000000.depth.png", "overwrite an input"});
  cases.push_back(
      {kK0 + "/000000.depth.png -o {O}/out.jpg", 2, "{O}/out.jpg", "unknown depth output type"});
  // A missing --out-dir is created (tools_test); a file in its place is refused.
  cases.push_back({kK0 + "/000000.depth.png --out-dir {G}/rig.yaml", 2, "{G}/rig.yaml",
                   "exists and is not a folder"});
  AddOutputFailures(&cases,
                    kK0 + "/000000.depth.png --depth-model " + kCap + "/depth-model.yaml -o {OUT}",
                    "out.exr");
  Check("hdr3d-convert-depth", cases);
}

TEST(BadInputs, Info) {
  std::vector<Case> cases;
  for (const auto* files : {&kBadExrs, &kBadPlys, &kBadRigs}) {
    for (const BadFile& f : *files) {
      // hdr3d-info checks every file and prints a summary of the good one on stdout. An EXR
      // it cannot open as one is "not a depth or radiance EXR".
      const bool exr = files == &kBadExrs && f.reason == "not an OpenEXR file";
      cases.push_back({"{G}/rig.yaml " + f.file, 2, f.file, exr ? "EXR" : f.reason, f.need});
    }
  }
  // A YAML file of a shape the readers refuse (tab indentation): the line and the reason, not
  // just "not a hdr3d YAML file".
  const std::string tabs =
      std::string(HDR3D_SOURCE_DIR) + "/tests/bad-inputs/rig_yaml/tab-indentation.yaml";
  cases.push_back({tabs, 2, tabs, "line 7: a line at column 0 must start a top-level key"});
  cases.push_back({"{B}/empty.pcd", 2, "{B}/empty.pcd", "not a PCD file"});
  cases.push_back({"{B}/magic.pcd", 2, "{B}/magic.pcd", "PCD"});
  cases.push_back({"{B}/dir.pcd", 2, "{B}/dir.pcd", "directory"});
  cases.push_back({"{G}/rig.yaml --report {G}/rig.yaml", 2, "{G}/rig.yaml", "overwrite an input"});
  AddOutputFailures(&cases, "{G}/rig.yaml --quiet --report {OUT}", "report.json", false);
  Check("hdr3d-info", cases);
}

TEST(BadInputs, ConvertCloud) {
  std::vector<Case> cases;
  AddBad(&cases, kBadPlys, "{BAD} -o {O}/out.ply");
  cases.push_back({"{B}/empty.pcd -o {O}/out.ply", 2, "{B}/empty.pcd", "not a PCD file"});
  cases.push_back({"{B}/magic.pcd -o {O}/out.ply", 2, "{B}/magic.pcd", "PCD"});
  cases.push_back({"{B}/dir.pcd -o {O}/out.ply", 2, "{B}/dir.pcd", "directory"});
  for (const char* f : {"bomb-ascii-1e9-points.ply", "bomb-binary-1e9-points.ply",
                        "nan-coordinate.ply", "truncated-binary.ply"}) {
    const std::string path = std::string(HDR3D_SOURCE_DIR) + "/tests/bad-inputs/ply/" + f;
    cases.push_back({path + " -o {O}/out.ply", 2, path, ""});
  }
  cases.push_back({"{G}/cloud.ply -o {G}/cloud.ply", 2, "{G}/cloud.ply", "overwrite an input"});
  cases.push_back({"{G}/cloud.ply -o {G}/./cloud.ply", 2, "{G}/./cloud.ply", "overwrite an input"});
  AddOutputFailures(&cases, "{G}/cloud.ply -o {OUT}", "out.ply");
  AddOutputFailures(&cases, "{G}/cloud.pcd -o {OUT}", "out.ply");
  cases.push_back({"{G}/cloud.ply --pose 1,2,3 -o {O}/out.ply", 2, "--pose", "tx,ty,tz"});
  cases.push_back({"{G}/cloud.ply --pose 0,0,0,0,0,0,2 -o {O}/out.ply", 2, "--pose", "unit"});
  cases.push_back({"{G}/cloud.ply --crop-m 1,1,1,0,0,0 -o {O}/out.ply", 2, "--crop-m", "min"});
  cases.push_back({"{G}/cloud.ply --voxel-m -1 -o {O}/out.ply", 2, "--voxel-m", ""});
  cases.push_back({"{G}/cloud.ply --poses {G}/rig.yaml -o {O}/out.ply", 2, "{G}/rig.yaml", ""});
  Check("hdr3d-convert-cloud", cases);
}

TEST(BadInputs, Synth) {
  std::vector<Case> cases;
  const std::string scene = "--scene " + kExamples + "/scenes/bulb-room.yaml";
  AddBad(&cases, kBadRigs, scene + " --rig {BAD} -o {O}/s");
  AddBad(&cases, kBadRigs, "--scene {BAD} --rig {G}/rig.yaml -o {O}/s");
  cases.push_back({"--scene {B}/scene-negative-radius.yaml --rig {G}/rig.yaml -o {O}/s", 2,
                   "{B}/scene-negative-radius.yaml", "radius"});
  cases.push_back({scene + " --rig {G}/rig.yaml --mode wyckoff --motion handheld -o {O}/s", 2,
                   "--motion", "sequence or nd-pair"});
  cases.push_back({scene + " --rig {G}/rig.yaml --speed-mps 1 -o {O}/s", 2, "--speed-mps",
                   "--motion handheld"});
  cases.push_back({scene + " --rig {G}/rig.yaml --trajectory {B}/missing.txt -o {O}/s", 2,
                   "{B}/missing.txt", ""});
  for (const char* k : {"0", "-1", "nan", "1,0"}) {
    cases.push_back(
        {scene + " --rig {G}/rig.yaml --exposures " + k + " -o {O}/s", 2, "--exposures", ""});
  }
  cases.push_back({scene + " --rig {G}/rig.yaml --mode nd-pair --nd-transmission 1,2 -o {O}/s", 2,
                   "--nd-transmission", ""});
  cases.push_back(
      {scene + " --rig {G}/rig.yaml --camera 5 -o {O}/s", 2, "{G}/rig.yaml", "no camera named"});
  cases.push_back({scene + " --rig {G}/rig.yaml -o {G}/rig.yaml", 2, "{G}/rig.yaml", ""});
  cases.push_back(
      {scene + " --rig {G}/rig.yaml -o {RO}/s", 1, "{RO}/s", "", Need::kReadOnlyFolder});
  cases.push_back({scene + " --rig {G}/rig.yaml -o {FULL}/s", 1, "{FULL}/s", "", Need::kFullDisk});
  Check("hdr3d-synth", cases);
}

TEST(BadInputs, Score) {
  std::vector<Case> cases;
  AddBad(&cases, kBadExrs, "--kind depth --estimate {BAD} --truth {G}/depth.exr");
  AddBad(&cases, kBadExrs, "--kind radiance --estimate {G}/radiance.exr --truth {BAD}");
  AddBad(&cases, kBadPlys, "--kind cloud --estimate {BAD} --truth {G}/cloud.ply");
  AddBad(&cases, kBadRigs, "--kind rig --estimate {BAD} --truth {G}/rig.yaml");
  cases.push_back(
      {"--kind trajectory --estimate {G}/rig.yaml --truth {G}/rig.yaml", 2, "{G}/rig.yaml", ""});
  cases.push_back({"--kind trajectory --estimate {B}/missing.txt --truth {G}/rig.yaml", 2,
                   "{B}/missing.txt", ""});
  cases.push_back({"--kind depth --estimate {G}/small.depth.exr --truth {G}/depth.exr", 2,
                   "{G}/small.depth.exr", "size"});
  cases.push_back(
      {"--kind depth --estimate {G}/depth.exr --truth {G}/depth.exr --report "
       "{G}/depth.exr",
       2, "{G}/depth.exr", "overwrite an input"});
  AddOutputFailures(&cases,
                    "--kind depth --estimate {G}/depth.exr --truth {G}/depth.exr "
                    "--report {OUT}",
                    "report.json");
  Check("hdr3d-score", cases);
}

TEST(BadInputs, EstimateResponse) {
  std::vector<Case> cases;
  const std::string wy = "{G}/wy/kinect0/";
  const std::string four = wy + "000000.colour.png " + wy + "000001.colour.png " + wy +
                           "000002.colour.png " + wy + "000003.colour.png";
  AddBad(&cases, kBadImages, wy + "000000.colour.png {BAD} --exposures 1,2 -o {O}/r.yaml");
  for (const char* k : {"0.125,0.25,0,1", "0.125,0.25,-0.5,1", "0.125,nan,0.5,1",
                        "0.125,0.25,0.25,1", "0.125,0.25,0.5"}) {
    cases.push_back({four + " --exposures " + k + " -o {O}/r.yaml", 2, "--exposures", ""});
  }
  cases.push_back({four + " --exposure-file {B}/exposures-zero.txt -o {O}/r.yaml", 2,
                   "{B}/exposures-zero.txt", "not an exposure > 0"});
  cases.push_back({four + " --exposure-file {B}/missing.txt -o {O}/r.yaml", 2, "{B}/missing.txt",
                   "no such file"});
  cases.push_back({wy + "000000.colour.png {G}/small.colour.png --exposures 1,2 -o {O}/r.yaml", 2,
                   "{G}/small.colour.png", "size"});
  cases.push_back({"{B}/dir.png --exposures 1,2 -o {O}/r.yaml", 2, "{B}/dir.png", "no input"});
  cases.push_back({"--capture {B}/missing --camera kinect0 -o {O}/r.yaml", 2, "{B}/missing", ""});
  cases.push_back({"--capture " + kCap + " --camera nosuch -o {O}/r.yaml", 2, "nosuch", ""});
  cases.push_back({four + " --exposures 0.125,0.25,0.5,1 -o " + wy + "000000.colour.png", 2,
                   wy + "000000.colour.png", "overwrite an input"});
  AddBad(&cases, kBadImages, "--kind distance --raw {BAD} --truth {G}/depth.exr -o {O}/m.yaml");
  AddBad(&cases, kBadExrs,
         "--kind distance --raw " + kK0 + "/000000.depth.png --truth {BAD} -o {O}/m.yaml");
  cases.push_back(
      {"--kind distance --raw {G}/small.depth.png --truth {G}/depth.exr -o "
       "{O}/m.yaml",
       2, "{G}/small.depth.png", "size"});
  AddOutputFailures(&cases, four + " --exposures 0.125,0.25,0.5,1 -o {OUT}", "r.yaml");
  Check("hdr3d-estimate-response", cases);
}

TEST(BadInputs, Comparagram) {
  std::vector<Case> cases;
  const std::string a = kK0 + "/000000.colour.png", b = kK0 + "/000001.colour.png";
  AddBad(&cases, kBadImages, a + " {BAD}");
  AddBad(&cases, kBadExrs, "--kind depth {G}/depth.exr {BAD}");
  cases.push_back({a + " {G}/small.colour.png", 2, "{G}/small.colour.png", "size"});
  cases.push_back(
      {"--kind depth {G}/depth.exr {G}/small.depth.exr", 2, "{G}/small.depth.exr", "size"});
  AddBad(&cases, kBadRigs, a + " " + b + " --response {BAD}");
  cases.push_back({a + " " + b + " --counts " + a, 2, a, "overwrite an input"});
  AddOutputFailures(&cases, a + " " + b + " --quiet --counts {OUT}", "counts.csv");
  Check("hdr3d-comparagram", cases);
}

TEST(BadInputs, Calibrate) {
  std::vector<Case> cases;
  // Unreadable images among good ones are skipped with a warning (docs/calibrate.md): --quiet
  // leaves the error alone, which names the image when none could be read.
  AddBad(&cases, kBadImages, "--quiet --images {BAD} --square-m 0.025 -o {O}/cam.yaml");
  cases.push_back(
      {"--images {B}/dir.png --square-m 0.025 -o {O}/cam.yaml", 2, "{B}/dir.png", "no input"});
  cases.push_back({"--images " + kK0 + "/000000.colour.png --right-images " + kK0 +
                       "/000000.colour.png " + kK0 +
                       "/000001.colour.png --out-right {O}/r.yaml "
                       "--square-m 0.025 -o {O}/l.yaml",
                   2, "--right-images", ""});
  cases.push_back({"--capture {B}/missing --square-m 0.025 -o {O}/rig.yaml", 2, "{B}/missing", ""});
  cases.push_back(
      {"--images " + kK0 + "/000000.colour.png --square-m 0.025 -o " + kK0 + "/000000.colour.png",
       2, kK0 + "/000000.colour.png", "overwrite an input"});
  Check("hdr3d-calibrate", cases);
}

TEST(BadInputs, MergeDepth) {
  std::vector<Case> cases;
  const std::string model = " --depth-model " + kCap + "/depth-model.yaml";
  const std::string a = kK0 + "/000000.depth.png", b = kK0 + "/000001.depth.png";
  AddBad(&cases, kBadImages, a + " {BAD}" + model + " -o {O}/m.exr");
  AddBad(&cases, kBadExrs, "{G}/depth.exr {BAD}" + model + " -o {O}/m.exr");
  AddBad(&cases, kBadRigs, a + " " + b + " --depth-model {BAD} -o {O}/m.exr");
  cases.push_back(
      {a + " {G}/small.depth.png" + model + " -o {O}/m.exr", 2, "{G}/small.depth.png", "size"});
  cases.push_back({"{G}/depth.exr {G}/small.depth.exr" + model + " -o {O}/m.exr", 2,
                   "{G}/small.depth.exr", "size"});
  cases.push_back({a + " " + b + model + " -o " + b, 2, b, "overwrite an input"});
  cases.push_back(
      {a + " " + b + model + " --rig {G}/rig.yaml -o {O}/m.exr", 2, "--rig", "--poses"});
  AddBad(&cases, kBadRigs, a + " " + b + model + " --poses {G}/poses.txt --rig {BAD} -o {O}/m.exr");
  cases.push_back({a + " " + b + model + " --poses {G}/poses-3.txt --rig {G}/rig.yaml -o {O}/m.exr",
                   2, "{G}/poses-3.txt", "lists 3 poses for 2 input(s) (expected 2)"});
  AddOutputFailures(&cases, a + " " + b + model + " -o {OUT}", "m.exr");
  Check("hdr3d-merge-depth", cases);
}

TEST(BadInputs, MergeImage) {
  std::vector<Case> cases;
  const std::string wy = "{G}/wy/kinect0/";
  const std::string two = wy + "000000.colour.png " + wy + "000001.colour.png";
  const std::string response = " --response {G}/cap/gt/response.yaml";
  AddBad(&cases, kBadImages,
         wy + "000000.colour.png {BAD} --exposures 1,2" + response + " -o {O}/r.exr");
  for (const char* k : {"0,1", "-1,1", "nan,1", "1"}) {
    cases.push_back({two + " --exposures " + k + response + " -o {O}/r.exr", 2, "--exposures", ""});
  }
  for (const char* f : {"zero", "negative", "nan"}) {
    const std::string frame = "{B}/frames/" + std::string(f) + ".yaml";
    cases.push_back({"--frame " + frame + response + " -o {O}/r.exr", 2, frame, "exposure_k"});
  }
  cases.push_back(
      {wy + "000000.colour.png {G}/small.colour.png --exposures 1,2" + response + " -o {O}/r.exr",
       2, "{G}/small.colour.png", "size"});
  AddBad(&cases, kBadRigs, two + " --exposures 1,2 --response {BAD} -o {O}/r.exr");
  cases.push_back({two + " --exposures 1,2" + response + " -o {G}/cap/gt/response.yaml", 2,
                   "{G}/cap/gt/response.yaml", "overwrite an input"});
  AddOutputFailures(&cases, two + " --exposures 0.125,0.25" + response + " -o {OUT}", "r.exr");
  // Motion compensation (--poses).
  const std::string frames = " --frame " + kK0 + "/000000.yaml " + kK0 + "/000001.yaml" + response;
  const std::string model = " --depth-model " + kCap + "/depth-model.yaml";
  cases.push_back({frames + " --poses {G}/poses-frames.txt" + model + " -o {O}/r.exr", 2, "--rig",
                   "go together"});
  cases.push_back({two + " --exposures 1,2" + response +
                       " --poses {G}/poses-frames.txt --rig {G}/rig.yaml -o {O}/r.exr",
                   2, "--poses", "needs --frame"});
  cases.push_back({frames + " --camera kinect0 -o {O}/r.exr", 2, "--camera", "needs --poses"});
  cases.push_back({frames + " --poses {G}/poses-frames.txt --rig {G}/rig.yaml -o {O}/r.exr", 2,
                   "--depth-model", "--preset"});
  cases.push_back({frames + " --poses {G}/poses.txt --rig {G}/rig.yaml" + model + " -o {O}/r.exr",
                   2, "{G}/poses.txt", "no pose labelled"});
  AddBad(&cases, kBadRigs,
         frames + " --poses {G}/poses-frames.txt --rig {BAD}" + model + " -o {O}/r.exr");
  AddBad(
      &cases, kBadRigs,
      frames + " --poses {G}/poses-frames.txt --rig {G}/rig.yaml --depth-model {BAD} -o {O}/r.exr");
  cases.push_back({frames + " --poses {B}/missing.txt --rig {G}/rig.yaml" + model + " -o {O}/r.exr",
                   2, "{B}/missing.txt", "no such file"});
  AddOutputFailures(
      &cases, frames + " --poses {G}/poses-frames.txt --rig {G}/rig.yaml" + model + " -o {OUT}",
      "r.exr");
  Check("hdr3d-merge-image", cases);
}

TEST(BadInputs, Odometry) {
  std::vector<Case> cases;
  const std::string two = kK0 + "/000000.yaml " + kK0 + "/000001.yaml";
  const std::string rig = " --rig " + kCap + "/rig.yaml",
                    model = " --depth-model " + kCap + "/depth-model.yaml",
                    response = " --response " + kCap + "/gt/response.yaml";
  AddBad(&cases, kBadRigs, two + " --rig {BAD}" + model + response + " -o {O}/t.txt");
  AddBad(&cases, kBadRigs, two + rig + " --depth-model {BAD}" + response + " -o {O}/t.txt");
  AddBad(&cases, kBadRigs, two + rig + model + " --response {BAD} -o {O}/t.txt");
  for (const char* f : {"zero", "negative", "nan"}) {
    const std::string frame = "{B}/frames/" + std::string(f) + ".yaml";
    cases.push_back({kK0 + "/000000.yaml " + frame + rig + model + response + " -o {O}/t.txt", 2,
                     frame, "exposure_k"});
  }
  cases.push_back({two + rig + model + response + " -o " + kK0 + "/000000.yaml", 2,
                   kK0 + "/000000.yaml", "overwrite an input"});
  AddOutputFailures(&cases, two + rig + model + response + " -o {OUT}", "t.txt");
  Check("hdr3d-odometry", cases);
}

TEST(BadInputs, Tonemap) {
  std::vector<Case> cases;
  AddBad(&cases, kBadExrs, "{BAD} -o {O}/t.png");
  cases.push_back(
      {"{B}/truncated.radiance.exr -o {O}/t.png", 2, "{B}/truncated.radiance.exr", "truncated"});
  cases.push_back({"{G}/depth.exr -o {O}/t.png", 2, "{G}/depth.exr", ""});
  cases.push_back(
      {"{G}/radiance.exr -o {G}/radiance.exr", 2, "{G}/radiance.exr", "overwrite an input"});
  AddOutputFailures(&cases, "{G}/radiance.exr -o {OUT}", "t.png");
  Check("hdr3d-tonemap", cases);
}

TEST(BadInputs, Colourmap) {
  std::vector<Case> cases;
  AddBad(&cases, kBadExrs, "{BAD} -o {O}/c.png");
  AddBad(&cases, kBadImages, "{BAD} -o {O}/c.png");
  cases.push_back(
      {"{G}/depth.exr --channel luminance -o {O}/c.png", 2, "--channel", "not a channel"});
  cases.push_back({"{G}/depth.exr --range 5,1 -o {O}/c.png", 2, "--range", "LO < HI"});
  cases.push_back({"{G}/depth.exr --range 1 -o {O}/c.png", 2, "--range", "LO,HI"});
  cases.push_back({"{G}/depth.exr -o {O}/c.unknown", 2, "{O}/c.unknown", ""});
  cases.push_back({"{G}/depth.exr -o {G}/depth.exr", 2, "{G}/depth.exr", "overwrite an input"});
  AddOutputFailures(&cases, "{G}/depth.exr -o {OUT}", "c.png");
  Check("hdr3d-colourmap", cases);
}

TEST(BadInputs, Groups) {
  std::vector<Case> cases;
  cases.push_back(
      {"--capture {B}/missing -o {O}/p.mk", 2, "{B}/missing", "no such capture folder"});
  cases.push_back({"--capture {G}/rig.yaml -o {O}/p.mk", 2, "{G}/rig.yaml", "is not a folder"});
  cases.push_back({"--capture {B} -o {O}/p.mk", 2, "{B}", "has no rig.yaml"});
  // {G} holds a rig.yaml but only captures, no camera folder.
  cases.push_back({"--capture {G} -o {O}/p.mk", 2, "{G}", "holds no frames"});
  cases.push_back({"--capture " + kCap + " -o {O}/p.txt", 2, "{O}/p.txt", "unknown plan type"});
  cases.push_back({"--capture " + kCap + " --group-size -1 -o {O}/p.mk", 2, "--group-size", ""});
  cases.push_back({"--capture " + kCap + " -o " + kCap + "/rig.yaml", 2, kCap + "/rig.yaml",
                   "overwrite an input"});
  // The plan's folder is created when missing (the pipeline's OUT), so only these two fail.
  cases.push_back(
      {"--capture " + kCap + " -o {RO}/p.mk", 1, "{RO}", "not writable", Need::kReadOnlyFolder});
  cases.push_back(
      {"--capture " + kCap + " -o {FULL}/p.json", 1, "{FULL}/p.json", "", Need::kFullDisk});
  Check("hdr3d-groups", cases);
}

TEST(BadInputs, Rig) {
  std::vector<Case> cases;
  AddBad(&cases, kBadRigs, "--rig {BAD} --export ros -o {O}/c.yaml");
  cases.push_back({"-o {O}/r.yaml", 2, "--fx", "give --fx"});
  cases.push_back({"--fx 500 -o {O}/r.yaml", 2, "--width", "--height"});
  cases.push_back({"--fx 500 --width 64 --height 48 --distortion 1,x -o {O}/r.yaml", 2,
                   "--distortion", "k1,k2,p1,p2,k3"});
  cases.push_back({"--camera-preset nosuch -o {O}/r.yaml", 2, "--camera-preset", "tum-fr2"});
  cases.push_back({"--import {B}/missing.json -o {O}/r.yaml", 2, "{B}/missing.json", ""});
  cases.push_back({"--import {G}/rig.yaml -o {O}/r.yaml", 2, "{G}/rig.yaml", "hdr3d YAML"});
  cases.push_back({"--import {G}/depth.exr -o {O}/r.yaml", 2, "{G}/depth.exr", ""});
  cases.push_back(
      {"--camera-preset primesense --poses {G}/rig.yaml -o {O}/r.yaml", 2, "{G}/rig.yaml", ""});
  cases.push_back(
      {"--rig {G}/rig.yaml --export ros --camera nosuch -o {O}/c.yaml", 2, "nosuch", ""});
  cases.push_back({"--rig {G}/rig.yaml --export open3d -o {O}/c.json", 2, "", "distortion"});
  cases.push_back({"--rig {G}/rig.yaml -o {G}/rig.yaml", 2, "{G}/rig.yaml", "overwrite an input"});
  AddOutputFailures(&cases, "--camera-preset primesense -o {OUT}", "r.yaml");
  Check("hdr3d-rig", cases);
}

TEST(BadInputs, Import) {
  std::vector<Case> cases;
  cases.push_back({"-o {O}/cap", 2, "--colour", "give --tum"});
  cases.push_back({"--tum {B}/missing -o {O}/cap", 2, "{B}/missing", "no such folder"});
  cases.push_back({"--tum {G} -o {O}/cap", 2, "{G}/rgb.txt", ""});
  cases.push_back({"--redwood {B}/missing -o {O}/cap", 2, "{B}/missing", "no such folder"});
  cases.push_back({"--colour {G}/missing.png -o {O}/cap", 2, "{G}/missing.png", ""});
  cases.push_back({"--depth {G}/small.depth.png --camera-preset nosuch -o {O}/cap", 2,
                   "--camera-preset", "tum-fr2"});
  cases.push_back({"--depth {G}/small.depth.png --camera-preset primesense --camera gt -o {O}/cap",
                   2, "--camera", ""});
  cases.push_back(
      {"--depth {G}/small.depth.png --camera-preset primesense -o {G}", 2, "{G}", "not empty"});
  cases.push_back(
      {"--bag {G}/small.depth.png -o {O}/cap", 2, "{G}/small.depth.png", "not a ROS 1 bag"});
  cases.push_back({"--bag {B}/missing.bag -o {O}/cap", 2, "{B}/missing.bag", ""});
  cases.push_back({"--colour-topic /x --tum {G} -o {O}/cap", 2, "--colour-topic", "--bag"});
  Check("hdr3d-import", cases);
}

TEST(BadInputs, Backproject) {
  std::vector<Case> cases;
  const std::string base = "--rig {G}/rig.yaml --camera kinect0 ";
  AddBad(&cases, kBadRigs, "--rig {BAD} --depth {G}/depth.exr -o {O}/p.ply");
  AddBad(&cases, kBadExrs, base + "--depth {BAD} -o {O}/p.ply");
  cases.push_back(
      {"--rig {B}/rig-80x60.yaml --depth {G}/depth.exr -o {O}/p.ply", 2, "{G}/depth.exr", "80x60"});
  cases.push_back(
      {base + "--depth {G}/small.depth.exr -o {O}/p.ply", 2, "{G}/small.depth.exr", "64x48"});
  cases.push_back({base + "--depth {G}/depth.exr --radiance {G}/small.depth.exr -o {O}/p.ply", 2,
                   "{G}/small.depth.exr", ""});
  cases.push_back(
      {"--rig {G}/rig.yaml --camera nosuch --depth {G}/depth.exr -o {O}/p.ply", 2, "nosuch", ""});
  for (const char* f : {"zero", "negative", "nan"}) {
    const std::string frame = "{B}/frames/" + std::string(f) + ".yaml";
    cases.push_back({base + "--depth {G}/depth.exr --frame " + frame +
                         " --response {G}/cap/gt/response.yaml -o {O}/p.ply",
                     2, frame, "exposure_k"});
  }
  cases.push_back(
      {base + "--depth {G}/depth.exr -o {G}/depth.exr", 2, "{G}/depth.exr", "overwrite an input"});
  AddOutputFailures(&cases, base + "--depth {G}/depth.exr -o {OUT}", "p.ply");
  Check("hdr3d-backproject", cases);
}

TEST(BadInputs, MergeCloud) {
  std::vector<Case> cases;
  AddBad(&cases, kBadPlys, "{G}/cloud.ply {BAD} -o {O}/m.ply");
  AddBad(&cases, kBadRigs, "{G}/cloud.ply {G}/cloud.ply --depth-model {BAD} -o {O}/m.ply");
  cases.push_back(
      {"{G}/cloud.ply {G}/cloud.ply -o {G}/cloud.ply", 2, "{G}/cloud.ply", "overwrite an input"});
  AddOutputFailures(&cases, "{G}/cloud.ply {G}/cloud.ply -o {OUT}", "m.ply");
  // A moving rig's clouds (--poses).
  const std::string two = "{G}/cloud.ply {G}/cloud.ply";
  cases.push_back({two + " --poses {G}/poses-3.txt -o {O}/m.ply", 2, "{G}/poses-3.txt",
                   "lists 3 poses for 2 input(s) (expected 2)"});
  cases.push_back({two + " --poses {G}/poses-3.txt --pose-stride 3 -o {O}/m.ply", 2,
                   "{G}/poses-3.txt", "at --pose-stride 3 (expected 4 to 6)"});
  cases.push_back({two + " --poses {G}/rig.yaml -o {O}/m.ply", 2, "{G}/rig.yaml", ""});
  cases.push_back({two + " --poses {B}/missing.txt -o {O}/m.ply", 2, "{B}/missing.txt", ""});
  cases.push_back(
      {two + " --poses {G}/poses.txt --method paper -o {O}/m.ply", 2, "--poses", "--method fuse"});
  cases.push_back({two + " --pose-stride 2 -o {O}/m.ply", 2, "--pose-stride", "--poses"});
  AddOutputFailures(&cases, two + " --poses {G}/poses.txt -o {OUT}", "m.ply");
  Check("hdr3d-merge-cloud", cases);
}

TEST(BadInputs, Render) {
  std::vector<Case> cases;
  const std::string view = " --rig {G}/rig.yaml --camera kinect0";
  AddBad(&cases, kBadPlys, "--cloud {BAD}" + view + " --png {O}/v.png");
  AddBad(&cases, kBadRigs, "--cloud {G}/cloud.ply --rig {BAD} --camera kinect0 --png {O}/v.png");
  AddBad(&cases, kBadRigs, "--cloud {G}/cloud.ply --view {BAD} --png {O}/v.png");
  cases.push_back({"--cloud {G}/cloud.ply --rig {G}/rig.yaml --camera kinect7 --png {O}/v.png", 2,
                   "kinect7", "rig"});
  cases.push_back({"--cloud {G}/cloud.ply" + view + " --png {G}/cloud.ply", 2, "{G}/cloud.ply",
                   "overwrite an input"});
  AddOutputFailures(&cases, "--cloud {G}/cloud.ply" + view + " --png {OUT}", "v.png");
  AddOutputFailures(&cases, "--cloud {G}/cloud.ply" + view + " --out-radiance {OUT}", "v.exr");
  // Views along a trajectory (--poses).
  cases.push_back({"--cloud {G}/cloud.ply" + view + " --poses {G}/rig.yaml --png {O}/v.png", 2,
                   "{G}/rig.yaml", ""});
  cases.push_back({"--cloud {G}/cloud.ply" + view + " --poses {G}/poses.txt --pose-index 2 " +
                       "--png {O}/v.png",
                   2, "{G}/poses.txt", "no --pose-index 2"});
  cases.push_back(
      {"--cloud {G}/cloud.ply" + view + " --poses {G}/poses.txt --orbit 4 --png " + "{O}/v.png", 2,
       "--poses", "--orbit"});
  cases.push_back({"--cloud {G}/cloud.ply" + view + " --poses {G}/poses.txt --png -", 2, "--poses",
                   "one file per view"});
  cases.push_back({"--cloud {G}/cloud.ply" + view + " --pose-index 0 --png {O}/v.png", 2,
                   "--pose-index", "--poses"});
  AddOutputFailures(
      &cases,
      "--cloud {G}/cloud.ply" + view + " --poses {G}/poses.txt --pose-index 1 " + "--png {OUT}",
      "v.png");
  Check("hdr3d-render", cases);
}

}  // namespace
}  // namespace hdr3d
