// Replays every input the fuzzers found (fuzz/regressions/<target>/) and every hand-made bad input
// (tests/bad-inputs/<target>/) through the very functions the fuzz targets run (fuzz/parsers.h):
// each must be accepted or refused with InputError, quickly, without a sanitizer report and
// without a huge allocation (docs/robustness.md).

#include <dlfcn.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <new>

#include "hdr3d/core/error.h"
#include "hdr3d/io/yaml_io.h"
#include "parsers.h"
#include "test_util.h"

namespace fs = std::filesystem;

// --- an allocation cap: a reader must refuse a declared size before allocating for it --------
//
// Any single allocation above 1 GB aborts the test binary with a message. In sanitizer builds
// ASan does it (max_allocation_size_mb); otherwise operator new and posix_memalign (OpenCV's
// allocator) are wrapped here.
constexpr size_t kAllocationCapBytes = size_t{1} << 30;

extern "C" const char* __asan_default_options() {
  return "max_allocation_size_mb=1024:allocator_may_return_null=0";
}

#if !defined(__SANITIZE_ADDRESS__)
namespace {

[[noreturn]] void AllocationBomb(size_t n) {
  std::fprintf(stderr,
               "fuzz_regressions_test: allocation of %zu bytes (cap %zu): a reader "
               "allocated for a declared size before checking it\n",
               n, kAllocationCapBytes);
  std::abort();
}

void* CappedNew(size_t n) {
  if (n > kAllocationCapBytes) AllocationBomb(n);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}

}  // namespace

void* operator new(size_t n) { return CappedNew(n); }
void* operator new[](size_t n) { return CappedNew(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t) noexcept { std::free(p); }

extern "C" int posix_memalign(void** out, size_t alignment, size_t n) {
  using Real = int (*)(void**, size_t, size_t);
  static const Real real = reinterpret_cast<Real>(dlsym(RTLD_NEXT, "posix_memalign"));
  if (n > kAllocationCapBytes) AllocationBomb(n);
  return real(out, alignment, n);
}
#endif

namespace hdr3d {
namespace {

struct Input {
  const fuzz::Target* target;
  fs::path path;
};

std::vector<Input> Inputs(const char* folder) {
  std::vector<const fuzz::Target*> targets;
  for (const fuzz::Target& t : fuzz::Targets()) targets.push_back(&t);
  targets.push_back(&fuzz::kPcdTarget);
  std::vector<Input> inputs;
  for (const fuzz::Target* t : targets) {
    const fs::path dir = fs::path(HDR3D_SOURCE_DIR) / folder / t->name;
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(dir)) {
      if (e.is_regular_file()) files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files) inputs.push_back({t, f});
  }
  return inputs;
}

void Replay(const std::vector<Input>& inputs) {
  for (const Input& in : inputs) {
    const std::string bytes = test::ReadText(in.path.string());
    const auto start = std::chrono::steady_clock::now();
    try {
      in.target->parse(bytes);
    } catch (const std::exception& e) {
      ADD_FAILURE() << in.target->name << " on " << in.path << ": " << e.what();
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_LT(seconds, 5.0) << in.target->name << " on " << in.path << " (a near-hang)";
  }
}

TEST(FuzzRegressions, EveryFoundInputIsAcceptedOrRefusedCleanly) {
  const std::vector<Input> inputs = Inputs("fuzz/regressions");
  EXPECT_GE(inputs.size(), 20u) << "fuzz/regressions/ lost its inputs";
  Replay(inputs);
}

TEST(FuzzRegressions, EveryBadInputIsAcceptedOrRefusedCleanly) {
  const std::vector<Input> inputs = Inputs("tests/bad-inputs");
  EXPECT_GE(inputs.size(), 15u) << "tests/bad-inputs/ lost its inputs";
  Replay(inputs);
}

// OpenCV's YAML parser recurses once per nesting level without a limit: a megabyte of '[' would
// overflow the stack. The readers refuse deep nesting before OpenCV sees it (made here rather
// than stored: the files are large).
TEST(FuzzRegressions, DeepNestingIsRefusedBeforeOpenCVParsesIt) {
  const std::string head = "%YAML:1.0\n---\nformat: hdr3d-rig\nversion: 1\n";
  for (const std::string& deep : {head + "cameras: " + std::string(1000000, '[') + "\n",
                                  head + "cameras: " +
                                      [] {
                                        std::string s;
                                        for (int i = 0; i < 200000; ++i) s += "{ a: ";
                                        return s;
                                      }() +
                                      "\n",
                                  head + "cameras:\n" + std::string(100000, ' ') + "a: 1\n"}) {
    const auto start = std::chrono::steady_clock::now();
    EXPECT_THROW(ParseRigYaml(deep, "deep.yaml"), InputError);
    EXPECT_EQ(SniffYamlFormat(deep), "");
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5);
  }
  // Nesting within the limit still parses (as far as the rig reader goes).
  const std::string ok = head + "cameras: " + std::string(60, '[') + std::string(60, ']') + "\n";
  try {
    ParseRigYaml(ok, "ok.yaml");
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).find("nested too deeply"), std::string::npos) << e.what();
  }
}

// Inputs that still fail, waiting for a fix in a file owned elsewhere (fuzz/pending/README.md).
// Run with --gtest_also_run_disabled_tests once fixed, then move them to fuzz/regressions/.
TEST(FuzzRegressions, DISABLED_PendingBugs) { Replay(Inputs("fuzz/pending")); }

// The cap itself works (a test that could not fail would prove nothing): in a child process, a
// 2 GB allocation must abort.
TEST(FuzzRegressions, AllocationCapCatchesABomb) {
  EXPECT_DEATH(
      {
        std::vector<char>* v = new std::vector<char>();
        v->resize(size_t{2} << 30);
        std::printf("%d\n", static_cast<int>((*v)[12345]));
      },
      "");
}

}  // namespace
}  // namespace hdr3d
