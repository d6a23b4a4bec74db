// One libFuzzer executable per target: fuzz_<HDR3D_FUZZ_TARGET> (fuzz/CMakeLists.txt). The
// target's function (parsers.h) returns on acceptance or InputError; anything else escapes and
// libFuzzer reports it (an uncaught exception aborts, sanitizers report memory and UB errors).

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>

#include "parsers.h"

namespace {

const hdr3d::fuzz::Target* g_target = nullptr;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // OpenCV logs parse errors on stderr; the fuzzer's own output is what matters.
  setenv("OPENCV_LOG_LEVEL", "SILENT", 1);
  const std::string name = HDR3D_FUZZ_TARGET;
  if (name == hdr3d::fuzz::kPcdTarget.name) {
#ifdef HDR3D_FUZZ_WITH_PCD
    g_target = &hdr3d::fuzz::kPcdTarget;
#endif
  } else {
    for (const hdr3d::fuzz::Target& t : hdr3d::fuzz::Targets()) {
      if (name == t.name) g_target = &t;
    }
  }
  if (g_target == nullptr) {
    std::cerr << "fuzz: unknown target " << name << "\n";
    std::abort();
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  g_target->parse(std::string(reinterpret_cast<const char*>(data), size));
  return 0;
}
