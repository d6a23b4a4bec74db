// The output layer and the input files (issue 27, docs/tools.md "Outputs"): special files are
// written through, never replaced; "-" is standard output where the format is known; a replaced
// file keeps its mode and owner; any name up to NAME_MAX works; every catchable terminating
// signal removes temporaries; outputs are checked before any work and a failing run leaves every
// existing output as it was; folder inputs skip hidden files; FIFOs and devices as inputs are
// refused, never waited on; a failed write to standard output fails the run.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <random>

#include "hdr3d/core/error.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/yaml_io.h"
#include "test_util.h"

namespace hdr3d {
namespace {

namespace fs = std::filesystem;

const std::string kTools = HDR3D_TOOLS_DIR;
const std::string kExamples = std::string(HDR3D_SOURCE_DIR) + "/examples";

// Signals this test sends must have their default action in the children (a shell or CI runner
// may have set SIGPIPE or others to be ignored, which children inherit), and no core files.
const bool kSignalsRestored = [] {
  for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE, SIGUSR1, SIGUSR2, SIGALRM, SIGXFSZ,
                  SIGXCPU, SIGVTALRM, SIGPROF, SIGIO, SIGABRT}) {
    struct sigaction old {};
    if (sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) signal(sig, SIG_DFL);
  }
  struct rlimit no_core {
    0, 0
  };
  setrlimit(RLIMIT_CORE, &no_core);
  return true;
}();

struct Sh {
  int exit_code;  // 128 + N when signal N ended the command
  std::string out, err;
};

// Runs `cmd` with sh in `dir` (cwd), stdout and stderr captured through files outside `dir`.
Sh RunSh(const test::ScratchDir& dir, const std::string& cmd) {
  const std::string out = dir.path().string() + ".stdout", err = dir.path().string() + ".stderr";
  const std::string full =
      "cd '" + dir.path().string() + "' && (" + cmd + ") >" + out + " 2>" + err + " </dev/null";
  const int status = std::system(full.c_str());
  Sh r{WIFEXITED(status) ? WEXITSTATUS(status) : -1, test::ReadText(out), test::ReadText(err)};
  fs::remove(out);
  fs::remove(err);
  return r;
}

std::string Tool(const std::string& name) { return kTools + "/" + name; }

PointCloud7 RandomCloud(size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  PointCloud7 c;
  c.points.resize(n);
  for (Point7& p : c.points) {
    p.x = u(rng) - 0.5f, p.y = u(rng) - 0.5f, p.z = 1.5f + u(rng);
    p.light_r = u(rng), p.light_g = u(rng), p.light_b = u(rng);
    p.certainty = 1, p.light_certainty = 1;
  }
  return c;
}

// The example rig with 64 x 48 sensors (quick to render and synthesise).
void WriteTinyRig(const std::string& path) {
  Rig rig = ReadRigYaml(kExamples + "/rig-two-kinects.yaml");
  for (RigCamera& c : rig.cameras) {
    for (CameraModel* m : {&c.colour, &c.depth}) {
      Intrinsics k = m->intrinsics();
      const double s = 64.0 / k.width;
      k.fx *= s, k.fy *= s, k.cx = (k.cx + 0.5) * s - 0.5, k.cy = (k.cy + 0.5) * s - 0.5;
      k.skew *= s, k.width = 64, k.height = 48;
      *m = CameraModel(k, m->distortion());
    }
  }
  WriteRigYaml(path, rig);
}

struct stat Lstat(const std::string& p) {
  struct stat st {};
  ::lstat(p.c_str(), &st);
  return st;
}

using test::Temporaries;

// Every regular file under `root` with its inode and bytes (a replaced file has a new inode).
std::map<std::string, std::string> Snapshot(const fs::path& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (!e.is_regular_file()) continue;
    out[e.path().string()] =
        std::to_string(Lstat(e.path().string()).st_ino) + ":" + test::ReadText(e.path().string());
  }
  return out;
}

class OutputLayer : public ::testing::Test {
 protected:
  void SetUp() override {
    WritePly(dir_ / "a.ply", RandomCloud(50, 1));
    ASSERT_EQ(RunSh(dir_, Tool("hdr3d-convert-cloud") + " a.ply --ascii -o expected.ply").exit_code,
              0);
    expected_ = test::ReadText(dir_ / "expected.ply");
    ASSERT_FALSE(expected_.empty());
  }
  test::ScratchDir dir_;
  std::string expected_;  // what `hdr3d-convert-cloud a.ply --ascii` writes
};

// --- 1. special files are written through -----------------------------------------------------

TEST_F(OutputLayer, AFifoOutputIsWrittenThroughAndStaysAFifo) {
  ASSERT_EQ(::mkfifo((dir_ / "pipe.ply").c_str(), 0644), 0);
  // The reader gives up after 10 s (the old code renamed a file over the FIFO and never opened it).
  const Sh r = RunSh(dir_, "timeout 10 cat pipe.ply > received & " + Tool("hdr3d-convert-cloud") +
                               " a.ply --ascii -o pipe.ply; code=$?; wait; exit $code");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(S_ISFIFO(Lstat(dir_ / "pipe.ply").st_mode)) << "the FIFO was replaced";
  EXPECT_EQ(test::ReadText(dir_ / "received"), expected_);
  EXPECT_EQ(Temporaries(dir_.path()), std::vector<std::string>{});
}

// Device nodes made here (CAP_MKNOD, as root in most containers): the null device takes the
// output (exit 0), the full device fails it with the true reason, and both stay devices.
TEST_F(OutputLayer, DeviceOutputsAreWrittenThroughWithTheTrueResult) {
  if (::mknod((dir_ / "null").c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0 ||
      ::mknod((dir_ / "full").c_str(), S_IFCHR | 0666, makedev(1, 7)) != 0 ||
      ::mknod((dir_ / "zero").c_str(), S_IFCHR | 0666, makedev(1, 5)) != 0) {
    GTEST_SKIP() << "cannot make device nodes here (" << std::strerror(errno) << ")";
  }
  Sh r = RunSh(dir_, Tool("hdr3d-convert-cloud") + " a.ply -o null --report zero");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  r = RunSh(dir_, Tool("hdr3d-convert-cloud") + " a.ply -o full");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(test::Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("full: write failed (disk full): No space left on device"),
            std::string::npos)
      << r.err;
  // As a user who may write the devices but not their folder: the old code failed with the false
  // reason "output directory ... is not writable".
  const std::string nobody = "setpriv --reuid=65534 --regid=65534 --clear-groups ";
  if (::geteuid() == 0 && RunSh(dir_, nobody + "true").exit_code == 0) {
    for (const char* node : {"null", "full"}) ::chmod((dir_ / node).c_str(), 0666);
    ::chmod(dir_.path().c_str(), 0755);
    r = RunSh(dir_, nobody + Tool("hdr3d-convert-cloud") + " a.ply -o null");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    r = RunSh(dir_, nobody + Tool("hdr3d-convert-cloud") + " a.ply -o full");
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
  }
  for (const char* node : {"null", "full", "zero"}) {
    EXPECT_TRUE(S_ISCHR(Lstat(dir_ / node).st_mode)) << node << " was replaced";
  }
  EXPECT_EQ(Temporaries(dir_.path()), std::vector<std::string>{});
}

// /dev/stdout (a link to /proc/self/fd/1) is the tool's standard output, whatever it is: here a
// regular file the shell opened.
TEST_F(OutputLayer, DevStdoutIsTheOpenDescriptor) {
  const Sh r = RunSh(dir_, Tool("hdr3d-convert-cloud") + " a.ply --ascii -o /proc/self/fd/1");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, expected_);
}

// A symbolic link to a regular file keeps the link; the file it points to is replaced.
TEST_F(OutputLayer, ASymlinkToAFileIsFollowedAndKept) {
  fs::create_directories(dir_ / "real");
  test::WriteText(dir_ / "real/out.ply", "old");
  fs::create_symlink("real/out.ply", dir_ / "link.ply");
  fs::create_symlink("real/new.ply", dir_ / "dangling.ply");
  Sh r = RunSh(dir_, Tool("hdr3d-convert-cloud") + " a.ply --ascii -o link.ply");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(S_ISLNK(Lstat(dir_ / "link.ply").st_mode)) << "the link was replaced";
  EXPECT_EQ(test::ReadText(dir_ / "real/out.ply"), expected_);
  r = RunSh(dir_, Tool("hdr3d-convert-cloud") + " a.ply --ascii -o dangling.ply");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(S_ISLNK(Lstat(dir_ / "dangling.ply").st_mode));
  EXPECT_EQ(test::ReadText(dir_ / "real/new.ply"), expected_);
  EXPECT_EQ(Temporaries(dir_.path()), std::vector<std::string>{});
}

// --- 2. "-" is standard output ------------------------------------------------------------------

TEST_F(OutputLayer, DashIsStandardOutputWhereTheFormatIsKnown) {
  Sh r = RunSh(dir_, Tool("hdr3d-convert-cloud") + " a.ply --ascii -o -");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, expected_);
  EXPECT_FALSE(fs::exists(dir_ / "-")) << "a file named '-' was written";
  r = RunSh(dir_, Tool("hdr3d-info") + " a.ply --quiet --report -");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"tool\": \"hdr3d-info\""), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir_ / "-"));
  // An image's format comes from its name: "-" is refused before any work, as a usage error.
  RadianceImage radiance;
  radiance.light = cv::Mat3f(8, 8, cv::Vec3f(0.5f, 0.5f, 0.5f));
  radiance.certainty = cv::Mat1f(8, 8, 1.0f);
  WriteRadianceExr(dir_ / "r.exr", radiance);
  r = RunSh(dir_, Tool("hdr3d-tonemap") + " r.exr -o -");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(test::Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("hdr3d-tonemap: error: -: an image's format is chosen by the extension"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.out, "");
}

// --- 3. mode and owner --------------------------------------------------------------------------

TEST_F(OutputLayer, AReplacedFileKeepsItsModeAndOwner) {
  test::WriteText(dir_ / "out.ply", "old");
  ASSERT_EQ(::chmod((dir_ / "out.ply").c_str(), 0600), 0);
  const bool root = ::geteuid() == 0;
  if (root) {
    ASSERT_EQ(::chown((dir_ / "out.ply").c_str(), 65534, 65534), 0);
  }
  const Sh r = RunSh(dir_, Tool("hdr3d-convert-cloud") + " a.ply --ascii -o out.ply");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const struct stat st = Lstat(dir_ / "out.ply");
  EXPECT_EQ(st.st_mode & 07777, 0600u);
  if (root) {
    EXPECT_EQ(st.st_uid, 65534u);
    EXPECT_EQ(st.st_gid, 65534u);
  }
  EXPECT_EQ(test::ReadText(dir_ / "out.ply"), expected_);
}

// --- 4. names up to NAME_MAX --------------------------------------------------------------------

TEST_F(OutputLayer, ATargetNameOf255BytesWorks) {
  const std::string name = std::string(251, 'n') + ".ply";
  ASSERT_EQ(name.size(), 255u);
  Sh r = RunSh(dir_, Tool("hdr3d-convert-cloud") + " a.ply --ascii -o " + name);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::ReadText(dir_ / name), expected_);
  const std::string one_more = std::string(252, 'n') + ".ply";
  r = RunSh(dir_, Tool("hdr3d-convert-cloud") + " a.ply --ascii -o " + one_more);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("file name is longer than 255 bytes"), std::string::npos) << r.err;
  EXPECT_EQ(Temporaries(dir_.path()), std::vector<std::string>{});
}

// --- 5. every catchable terminating signal ------------------------------------------------------

TEST(OutputSignals, EveryTerminatingSignalRemovesTemporaries) {
  for (int sig : {SIGQUIT, SIGPIPE, SIGUSR1, SIGUSR2, SIGALRM, SIGXFSZ, SIGXCPU, SIGVTALRM, SIGPROF,
                  SIGIO, SIGABRT, SIGRTMIN + 3}) {
    test::ScratchDir dir;
    WriteFileAtomically(dir / "out.txt", "previous");
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      AtomicOutput a(dir / "out.txt"), b(dir / "other.bin");
      test::WriteText(a.temp_path(), "half-written");
      test::WriteText(b.temp_path(), "half-written");
      kill(getpid(), sig);
      _exit(0);  // not reached: the signal ends the process
    }
    int status = 0;
    waitpid(pid, &status, 0);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == sig) << "signal " << sig;
    EXPECT_EQ(test::ReadText(dir / "out.txt"), "previous");
    EXPECT_EQ(dir.Count(), 1u) << "temporaries left after signal " << sig << " (" << strsignal(sig)
                               << ")";
  }
}

// A tool past its file size limit dies of SIGXFSZ in the middle of writing its temporary: the
// temporary goes, the earlier output stays.
TEST_F(OutputLayer, AToolKilledBySigxfszLeavesNoTemporary) {
  WritePly(dir_ / "big.ply", RandomCloud(20000, 2));
  test::WriteText(dir_ / "out.ply", "previous");
  const Sh r = RunSh(
      dir_, "ulimit -f 64; exec " + Tool("hdr3d-convert-cloud") + " big.ply --ascii -o out.ply");
  EXPECT_EQ(r.exit_code, 128 + SIGXFSZ) << r.err;
  EXPECT_EQ(test::ReadText(dir_ / "out.ply"), "previous");
  EXPECT_EQ(Temporaries(dir_.path()), std::vector<std::string>{});
}

// --- 6. checked before any work; a failing run changes nothing ---------------------------------

TEST_F(OutputLayer, RenderChecksEveryOutputBeforeWritingAny) {
  WriteTinyRig(dir_ / "rig.yaml");
  const std::string render = Tool("hdr3d-render") + " --cloud a.ply --rig rig.yaml --camera " +
                             "kinect0 --png v.png --out-depth d.exr";
  ASSERT_EQ(RunSh(dir_, render).exit_code, 0);
  const auto before = Snapshot(dir_.path());
  for (const std::string& bad : {std::string(" --coverage c.foo"), std::string(" --coverage c"),
                                 std::string(" --out-radiance no/such/folder/r.exr"),
                                 std::string(" --report no/such/r.json")}) {
    const Sh r = RunSh(dir_, render + bad);
    EXPECT_NE(r.exit_code, 0) << bad;
    EXPECT_EQ(test::Lines(r.err), 1) << r.err;
    EXPECT_EQ(Snapshot(dir_.path()), before) << "an output was replaced by a failing run:" << bad;
  }
  EXPECT_EQ(RunSh(dir_, render + " --coverage c.foo").exit_code, 2);  // a usage error
}

// hdr3d-synth that finds no board pose fails after rendering: the capture already in OUT stays
// as it was (no rig.yaml, depth-model.yaml or gt/ file replaced).
TEST_F(OutputLayer, SynthThatFailsLeavesAnExistingCaptureAsItWas) {
  WriteTinyRig(dir_ / "rig.yaml");
  const std::string synth = Tool("hdr3d-synth") + " --rig rig.yaml --mode checkerboard " +
                            "--views 1 --supersampling 1 -o cap";
  ASSERT_EQ(RunSh(dir_, synth).exit_code, 0);
  const auto before = Snapshot(dir_ / "cap");
  ASSERT_GT(before.size(), 5u);
  const Sh r = RunSh(dir_, synth + " --board 100x100 --seed 7");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(test::Lines(r.err), 1) << r.err;
  EXPECT_EQ(Snapshot(dir_ / "cap"), before) << "a failing run replaced files of the capture";
  EXPECT_EQ(Temporaries(dir_.path()), std::vector<std::string>{});
}

// The transaction itself: nothing is renamed before Commit(); without it, nothing stays.
TEST(OutputTransaction, CommitsAllOrNothing) {
  test::ScratchDir dir;
  WriteFileAtomically(dir / "a.txt", "old a");
  {
    OutputTransaction tx;
    WriteFileAtomically(dir / "a.txt", "new a");
    WriteFileAtomically(dir / "b.txt", "new b");
    EXPECT_EQ(test::ReadText(dir / "a.txt"), "old a");
    EXPECT_FALSE(fs::exists(dir / "b.txt"));
  }
  EXPECT_EQ(test::ReadText(dir / "a.txt"), "old a");
  EXPECT_EQ(dir.Count(), 1u);
  {
    OutputTransaction tx;
    WriteFileAtomically(dir / "a.txt", "new a");
    WriteFileAtomically(dir / "b.txt", "new b");
    EXPECT_THROW(OutputTransaction(), std::logic_error);
    tx.Commit();
  }
  EXPECT_EQ(test::ReadText(dir / "a.txt"), "new a");
  EXPECT_EQ(test::ReadText(dir / "b.txt"), "new b");
  EXPECT_EQ(dir.Count(), 2u);
}

// --- 7. inputs
// ------------------------------------------------------------------------------------

TEST_F(OutputLayer, AFolderInputSkipsHiddenTemporaries) {
  fs::create_directories(dir_ / "in");
  WritePly(dir_ / "in/a.ply", RandomCloud(50, 1));
  WritePly(dir_ / "in/.a.tmp123_0.ply", RandomCloud(80, 3));  // a complete temporary of a run
  WritePly(dir_ / "in/.hdr3d.tmp123_1.ply", RandomCloud(80, 4));
  const Sh r = RunSh(dir_, Tool("hdr3d-merge-cloud") + " in 'in/*.ply' -o m.ply --report r.json");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const std::string report = test::ReadText(dir_ / "r.json");
  EXPECT_NE(report.find("in/a.ply"), std::string::npos) << report;
  EXPECT_EQ(report.find(".tmp123"), std::string::npos) << "a hidden file was taken:\n" << report;
}

TEST_F(OutputLayer, FifoAndDeviceInputsAreRefusedNotWaitedOn) {
  for (const char* name : {"f.ply", "f.pcd", "f.yaml", "f.exr", "f.png", "list.txt"}) {
    ASSERT_EQ(::mkfifo((dir_ / name).c_str(), 0644), 0);
  }
  fs::create_symlink("/dev/zero", dir_ / "zero.ply");
  // Every reader path: PLY, PCD, YAML, EXR, images, an @list. `timeout` ends a run that waits.
  const std::vector<std::pair<std::string, std::string>> runs = {
      {"hdr3d-info f.ply", "f.ply"},
      {"hdr3d-convert-cloud f.pcd -o o.ply", "f.pcd"},
      {"hdr3d-info f.yaml", "f.yaml"},
      {"hdr3d-tonemap f.exr -o o.png", "f.exr"},
      {"hdr3d-convert-depth f.png -o o.exr", "f.png"},
      {"hdr3d-merge-cloud @list.txt -o o.ply", "list.txt"},
      {"hdr3d-info zero.ply", "zero.ply"},
  };
  for (const auto& [cmd, file] : runs) {
    const Sh r = RunSh(dir_, "timeout 10 " + kTools + "/" + cmd);
    EXPECT_EQ(r.exit_code, 2) << cmd << "\n" << r.err;
    EXPECT_EQ(test::Lines(r.err), 1) << cmd << "\n" << r.err;
    EXPECT_NE(r.err.find(file + ": is not a regular file"), std::string::npos) << cmd << "\n"
                                                                               << r.err;
  }
}

// --- 8. standard output errors ------------------------------------------------------------------

TEST_F(OutputLayer, AFailedWriteToStandardOutputFailsTheRun) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full here";
  for (const std::string& cmd :
       {Tool("hdr3d-info") + " a.ply", Tool("hdr3d-convert-cloud") + " a.ply -o -"}) {
    const Sh r = RunSh(dir_, cmd + " > /dev/full");
    EXPECT_EQ(r.exit_code, 1) << cmd << "\n" << r.err;
    EXPECT_EQ(test::Lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(": error: cannot write to standard output: No space left on device"),
              std::string::npos)
        << r.err;
  }
  const Sh r = RunSh(dir_, Tool("hdr3d-info") + " a.ply >&-");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("cannot write to standard output: Bad file descriptor"), std::string::npos)
      << r.err;
}

// --- 9. the acceptance case: real /dev nodes in a private mount namespace ----------------------

// As root with unshare(1): a tmpfs over /dev in a private mount namespace, holding a mknod'd
// null (c 1 3), full (c 1 7), a FIFO with a reader and the stdout link; a tool writing to each
// leaves every node as it was and gives the documented result.
TEST_F(OutputLayer, MountNamespaceDevNodesStayDevices) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root (unshare -m, mount, mknod)";
  if (RunSh(dir_, "unshare -m true").exit_code != 0) {
    GTEST_SKIP() << "unshare -m is not permitted here";
  }
  const std::string cc = Tool("hdr3d-convert-cloud") + " a.ply --ascii";
  const std::string script =
      "set -u; mount -t tmpfs -o mode=755 tmpfs /dev || exit 90; "
      "mknod -m 666 /dev/null c 1 3 && mknod -m 666 /dev/full c 1 7 && mkfifo /dev/fifo && "
      "ln -s /proc/self/fd/1 /dev/stdout || exit 91; " +
      cc + " -o /dev/null; echo null=$? >> results; " + cc +
      " -o /dev/full 2>> full.err; echo full=$? >> results; "
      "timeout 10 cat /dev/fifo > fifo.received & " +
      cc + " -o /dev/fifo; echo fifo=$? >> results; wait; " + cc +
      " -o /dev/stdout > stdout.received; echo stdout=$? >> results; "
      "stat -c '%n %F %t,%T' /dev/null /dev/full /dev/fifo /dev/stdout >> results";
  test::WriteText(dir_ / "script.sh", script);
  const Sh r = RunSh(dir_, "unshare -m --propagation private sh script.sh");
  if (r.exit_code == 90) GTEST_SKIP() << "cannot mount a tmpfs in the namespace: " << r.err;
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string results = test::ReadText(dir_ / "results");
  EXPECT_NE(results.find("null=0"), std::string::npos) << results;
  EXPECT_NE(results.find("full=1"), std::string::npos) << results;
  EXPECT_NE(results.find("fifo=0"), std::string::npos) << results;
  EXPECT_NE(results.find("stdout=0"), std::string::npos) << results;
  EXPECT_NE(results.find("/dev/null character special file 1,3"), std::string::npos) << results;
  EXPECT_NE(results.find("/dev/full character special file 1,7"), std::string::npos) << results;
  EXPECT_NE(results.find("/dev/fifo fifo"), std::string::npos) << results;
  EXPECT_NE(results.find("/dev/stdout symbolic link"), std::string::npos) << results;
  const std::string full_err = test::ReadText(dir_ / "full.err");
  EXPECT_EQ(test::Lines(full_err), 1) << full_err;
  EXPECT_NE(full_err.find("/dev/full: write failed (disk full): No space left on device"),
            std::string::npos)
      << full_err;
  EXPECT_EQ(test::ReadText(dir_ / "fifo.received"), expected_);
  EXPECT_EQ(test::ReadText(dir_ / "stdout.received"), expected_);
}

}  // namespace
}  // namespace hdr3d
