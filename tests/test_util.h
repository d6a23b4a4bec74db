#pragma once
// Helpers shared by the tests: data locations and scratch folders.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace hdr3d::test {

// Files under `dir` (recursively) whose names hold ".tmp": the temporaries AtomicOutput writes
// (.hdr3d.tmp<pid>_<n><ext>, and .<stem>.tmp... of earlier versions).
inline std::vector<std::string> Temporaries(const std::filesystem::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (e.path().filename().string().find(".tmp") != std::string::npos) {
      out.push_back(e.path().string());
    }
  }
  return out;
}

// ../shared/data/dev beside the repository, or "" when this clone has no such folder.
inline std::string DevDataDir() {
  const std::filesystem::path dir(HDR3D_DEV_DATA_DIR);
  return std::filesystem::is_directory(dir) ? dir.string() : "";
}

// A fresh empty folder for one test, removed afterwards.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("hdr3d-test-" + std::string(info->test_suite_name()) + "-" + info->name() + "-" +
             std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() { std::filesystem::remove_all(path_); }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }
  // Number of entries in the folder (to check that nothing was left behind).
  size_t Count() const {
    size_t n = 0;
    for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(path_)) ++n;
    return n;
  }

 private:
  std::filesystem::path path_;
};

inline void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

inline std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// What a tool run printed and returned.
struct ToolResult {
  int exit_code;
  std::string out, err;
};

// Runs HDR3D_TOOLS_DIR/`args` (the tool name first) with no standard input, capturing stdout and
// stderr through files in `dir` (removed afterwards).
inline ToolResult RunTool(const ScratchDir& dir, const std::string& args) {
  const std::string out = dir / ".stdout", err = dir / ".stderr";
  const std::string cmd =
      std::string(HDR3D_TOOLS_DIR) + "/" + args + " >" + out + " 2>" + err + " </dev/null";
  const int status = std::system(cmd.c_str());
  ToolResult r{WIFEXITED(status) ? WEXITSTATUS(status) : -1, ReadText(out), ReadText(err)};
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}

inline int Lines(const std::string& s) {
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

}  // namespace hdr3d::test

#define HDR3D_REQUIRE_DEV_DATA(subdir)                                                  \
  do {                                                                                  \
    if (::hdr3d::test::DevDataDir().empty() ||                                          \
        !std::filesystem::is_directory(::hdr3d::test::DevDataDir() + "/" + (subdir))) { \
      GTEST_SKIP() << "../shared/data/dev/" << (subdir)                                 \
                   << " is absent (a clone outside the hdr3d workplace): skipping";     \
    }                                                                                   \
  } while (0)
