#pragma once
// What every fuzz target does with one input, shared by the libFuzzer executables (fuzz_main.cc)
// and by the ctest regression test (tests/robustness/fuzz_regressions_test.cc), so that a crash
// found by fuzzing is replayed exactly by the ordinary test suite.
//
// Each function feeds the bytes to one reader of outside data. It returns normally when the
// reader accepts the input or refuses it with hdr3d::InputError (the two correct outcomes) and
// lets anything else escape: any other exception, a crash, a sanitizer report, a timeout or an
// allocation beyond the fuzzer's limits is a bug. Where the format has a writer, an accepted
// input is also written back and read again, and that second read must succeed (and, for the
// exact formats, give the same result): a file hdr3d writes must always be one it reads.

#include <string>
#include <vector>

namespace hdr3d::fuzz {

using ParseFunction = void (*)(const std::string& bytes);

struct Target {
  const char* name;     // fuzz_<name> executable, fuzz/regressions/<name>/, corpus/<name>/
  ParseFunction parse;  // throws only on a bug (InputError is swallowed inside)
  const char* readers;  // the library functions exercised, for docs and reports
};

// Every target except pcd (which needs PCL and lives in parsers_pcd.cc).
const std::vector<Target>& Targets();

// The numeric target (parsers_numeric.cc): the bytes are the values of small clouds and depth
// maps with arbitrary finite floats, run through the merges, the renderer and the tonemaps.
void ParseNumericInput(const std::string& bytes);

// The PCD target (hdr3d_pcl). Declared here, defined in parsers_pcd.cc.
void ParsePcdInput(const std::string& bytes);
inline constexpr Target kPcdTarget = {"pcd", ParsePcdInput, "ReadPcd (via a temporary file)"};

// A per-process scratch file name for readers that only take a path (PCD, boards YAML) and for
// the EXR write-back: in /dev/shm when it exists, else $TMPDIR or /tmp.
std::string ScratchPath(const std::string& extension);

// Writes `bytes` to `path` (truncating); throws std::runtime_error on failure.
void WriteScratch(const std::string& path, const std::string& bytes);

}  // namespace hdr3d::fuzz
