// Interrupt safety (docs/robustness.md): SIGINT or SIGTERM at any moment of a run leaves every
// output either as it was before or complete, never truncated, and no temporary file behind.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <thread>

#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/frame_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/yaml_io.h"
#include "test_util.h"

extern char** environ;

namespace hdr3d {
namespace {

namespace fs = std::filesystem;

// A shell running this test in the background may have set SIGINT to be ignored, which children
// inherit: restore the default actions before anything (an AtomicOutput) looks at them.
const bool kSignalsRestored = [] {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    if (sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) signal(sig, SIG_DFL);
  }
  return true;
}();

using test::Temporaries;

// Starts HDR3D_TOOLS_DIR/<args[0]> with stdout and stderr to /dev/null; returns its pid.
pid_t Spawn(const std::vector<std::string>& args) {
  std::vector<std::string> full = args;
  full[0] = std::string(HDR3D_TOOLS_DIR) + "/" + args[0];
  std::vector<char*> argv;
  for (std::string& a : full) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t defaults;
  sigemptyset(&defaults);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&defaults, sig);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGDEF);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &actions, &attr, argv.data(), environ);
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

// Waits for `pid`; true when a signal ended it.
bool Killed(pid_t pid, int* code) {
  int status = 0;
  waitpid(pid, &status, 0);
  *code = WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
  return WIFSIGNALED(status);
}

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

PointCloud7 RandomCloud(size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 4.0f);
  PointCloud7 c;
  c.points.resize(n);
  for (Point7& p : c.points) {
    p.x = u(rng) - 2, p.y = u(rng) - 2, p.z = u(rng) + 0.5f;
    p.light_r = u(rng), p.light_g = u(rng), p.light_b = u(rng);
    p.certainty = u(rng), p.light_certainty = 1;
  }
  return c;
}

// A cloud conversion of 200 000 points (a 16 MB ASCII write), interrupted at delays spread over its
// run time: the output is the previous one or the complete new one, and no temporary is left.
TEST(Interrupt, ConvertCloudLeavesThePreviousOutputOrTheNewOneNeverAPartialOne) {
  test::ScratchDir dir;
  const size_t n = 200000;
  WritePly(dir / "a.ply", RandomCloud(n, 1));
  WritePly(dir / "b.ply", RandomCloud(n, 2));
  // The two complete versions of the output, and how long writing one takes.
  ASSERT_EQ(test::RunTool(dir, "hdr3d-convert-cloud " + dir / "b.ply --ascii -o " + dir / "new.ply")
                .exit_code,
            0);
  const std::string new_bytes = test::ReadText(dir / "new.ply");
  fs::remove(dir / "new.ply");
  const auto start = std::chrono::steady_clock::now();
  ASSERT_EQ(test::RunTool(dir, "hdr3d-convert-cloud " + dir / "a.ply --ascii -o " + dir / "out.ply")
                .exit_code,
            0);
  const double run_s = Seconds(start);
  const std::string old_bytes = test::ReadText(dir / "out.ply");
  ASSERT_NE(old_bytes, new_bytes);

  int interrupted = 0, completed = 0;
  for (int sig : {SIGINT, SIGTERM}) {
    for (double fraction : {0.1, 0.3, 0.5, 0.7, 0.9}) {
      const pid_t pid =
          Spawn({"hdr3d-convert-cloud", dir / "b.ply", "--ascii", "-o", dir / "out.ply"});
      ASSERT_GT(pid, 0);
      std::this_thread::sleep_for(std::chrono::duration<double>(fraction * run_s));
      kill(pid, sig);
      int code = 0;
      const bool killed = Killed(pid, &code);
      const std::string what = "signal " + std::to_string(sig) + " at " + std::to_string(fraction) +
                               " of " + std::to_string(run_s) + " s";
      const std::string now = test::ReadText(dir / "out.ply");
      EXPECT_TRUE(now == old_bytes || now == new_bytes)
          << what << ": output is neither version (" << now.size() << " bytes)";
      EXPECT_EQ(Temporaries(dir.path()), std::vector<std::string>{}) << what;
      if (killed) {
        EXPECT_EQ(code, -sig) << what;  // the process still dies of the signal
        ++interrupted;
      } else {
        EXPECT_EQ(code, 0) << what;
        ++completed;
      }
      if (now == new_bytes) test::WriteText(dir / "out.ply", old_bytes);
    }
  }
  EXPECT_GT(interrupted, 3) << "too few runs were interrupted to show anything";
  std::cout << "[ INFO     ] " << interrupted << " runs interrupted, " << completed
            << " completed before the signal (a full run takes " << run_s << " s)\n";
}

// hdr3d-synth writes many files: after an interrupt each one present is complete (decodes) and
// no temporary is left.
TEST(Interrupt, SynthLeavesOnlyCompleteFiles) {
  test::ScratchDir dir;
  const std::string ex = std::string(HDR3D_SOURCE_DIR) + "/examples";
  // The example rig at a quarter of its resolution (160 x 120), so that a run takes a second.
  Rig rig = ReadRigYaml(ex + "/rig-two-kinects.yaml");
  for (RigCamera& c : rig.cameras) {
    for (CameraModel* m : {&c.colour, &c.depth}) {
      Intrinsics k = m->intrinsics();
      k.fx /= 4, k.fy /= 4, k.skew /= 4, k.cx = (k.cx + 0.5) / 4 - 0.5;
      k.cy = (k.cy + 0.5) / 4 - 0.5, k.width /= 4, k.height /= 4;
      *m = CameraModel(k, m->distortion());
    }
  }
  WriteRigYaml(dir / "rig.yaml", rig);
  const std::vector<std::string> args = {"hdr3d-synth",
                                         "--scene",
                                         ex + "/scenes/bulb-room.yaml",
                                         "--rig",
                                         dir / "rig.yaml",
                                         "--frames",
                                         "6",
                                         "--supersampling",
                                         "1",
                                         "--ir",
                                         "-o",
                                         dir / "s"};
  const auto start = std::chrono::steady_clock::now();
  int code = 0;
  Killed(Spawn(args), &code);
  ASSERT_EQ(code, 0);
  const double run_s = Seconds(start);
  int interrupted = 0;
  for (double fraction : {0.15, 0.4, 0.6, 0.85}) {
    fs::remove_all(dir / "s");
    const pid_t pid = Spawn(args);
    std::this_thread::sleep_for(std::chrono::duration<double>(fraction * run_s));
    kill(pid, fraction < 0.5 ? SIGINT : SIGTERM);
    interrupted += Killed(pid, &code);
    if (!fs::exists(dir / "s")) continue;
    EXPECT_EQ(Temporaries(dir / "s"), std::vector<std::string>{}) << fraction;
    for (const auto& e : fs::recursive_directory_iterator(dir / "s")) {
      if (!e.is_regular_file()) continue;
      const std::string p = e.path().string(), ext = e.path().extension().string();
      if (ext == ".png") {
        EXPECT_FALSE(cv::imread(p, cv::IMREAD_UNCHANGED).empty()) << p;
      } else if (ext == ".exr") {
        EXPECT_NE(SniffExrKind(ReadFileBytes(p)), "") << p;
        EXPECT_NO_THROW(SniffExrKind(ReadFileBytes(p)) == "depth" ? (void)ReadDepthExr(p)
                                                                  : (void)ReadRadianceExr(p))
            << p;
      } else if (ext == ".ply") {
        EXPECT_NO_THROW(ReadPly(p)) << p;
      } else if (ext == ".yaml") {
        EXPECT_NE(SniffYamlFormat(ReadFileBytes(p)), "") << p;
      }
    }
  }
  EXPECT_GT(interrupted, 1);
}

// The mechanism itself, in a child process: an uncommitted temporary is removed when SIGINT or
// SIGTERM arrives, the target keeps its previous content, and the process dies of the signal.
TEST(Interrupt, SignalRemovesUncommittedTemporaries) {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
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
    int code = 0;
    EXPECT_TRUE(Killed(pid, &code)) << sig;
    EXPECT_EQ(code, -sig);
    EXPECT_EQ(test::ReadText(dir / "out.txt"), "previous");
    EXPECT_EQ(dir.Count(), 1u) << "temporaries left after signal " << sig;
  }
}

// A program that handles the signal itself (hdr3d-capture stops recording cleanly) keeps its
// handler: AtomicOutput only installs its own where the action is the default.
TEST(Interrupt, AProgramsOwnHandlerIsKept) {
  test::ScratchDir dir;
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    signal(SIGTERM, [](int) { _exit(42); });
    AtomicOutput a(dir / "out.txt");
    kill(getpid(), SIGTERM);
    _exit(0);
  }
  int code = 0;
  Killed(pid, &code);
  EXPECT_EQ(code, 42);
}

}  // namespace
}  // namespace hdr3d
