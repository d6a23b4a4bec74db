cmake_minimum_required(VERSION 3.18)
# C is enabled because PCL's config pulls VTK's MPI::MPI_C target (see ../shared/PLATFORM.md).
project(hdr3d VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HDR3D_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HDR3D_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
option(HDR3D_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HDR3D_WITH_PCL "Build the PCL-based PCD reader and the tools that need it" ON)
option(HDR3D_BUILD_FUZZERS "Build the libFuzzer targets (clang only; fuzz/, docs/robustness.md)" OFF)

# Executables record only the shared libraries they call: PCL's link interface names ~60 VTK and
# Qt libraries none of our code uses, and loading them cost a quarter of each tool's start-up.
add_link_options(LINKER:--as-needed)

if(HDR3D_SANITIZE)
  # UBSan's arithmetic checks (and float-cast-overflow, which GCC's -fsanitize=undefined leaves
  # out: a NaN or an out-of-range float turned into an index). Its four pointer checks are left
  # to ASan, which already stops a null or out-of-bounds access; they instrumented every access
  # and made each file 2-3 times slower to compile (docs/robustness.md). The clang fuzz tree
  # keeps the full -fsanitize=undefined.
  add_compile_options(-fsanitize=address,undefined,float-cast-overflow
                      -fno-sanitize=alignment,null,object-size,pointer-overflow
                      -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# In the sanitizer tree the code around the library (the tests, the tools' command lines, the
# benchmarks) is compiled at -O1: under ASan + UBSan, -O2 made such a file 1.5-2x slower to
# compile (calib_test.cc 75 s against 48 s, own_data_test.cc 93 s against 49 s), and the library,
# where the work runs, keeps -O2. Not -O0 (28 s and 21 s): the out-of-line copies of Eigen's and
# the standard library's templates that a test file emits are shared with the library's at link
# time, and -O0 copies made library code 7x slower (Synth.CheckerboardCornersAreUnbiased 90 s
# against 13 s at -O1 and -O2; docs/robustness.md).
set(HDR3D_GLUE_OPTIONS "")
if(HDR3D_SANITIZE)
  set(HDR3D_GLUE_OPTIONS -O1)
endif()

# Warnings as errors on our own targets only (dependency headers are included as SYSTEM).
set(HDR3D_WARNINGS -Wall -Wextra -Werror)
if(HDR3D_SANITIZE)
  # GCC 12 reports false -Wmaybe-uninitialized inside libstdc++ (std::regex, std::function)
  # when instrumenting for ASan.
  list(APPEND HDR3D_WARNINGS -Wno-maybe-uninitialized)
endif()

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenEXR 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(nanoflann REQUIRED)
# io/rosbag.cc: a ROS bag's bz2 and lz4 chunks (libbz2-dev, liblz4-dev).
find_path(HDR3D_BZLIB_H bzlib.h REQUIRED)
find_path(HDR3D_LZ4FRAME_H lz4frame.h REQUIRED)
find_path(HDR3D_EXIF_H libexif/exif-data.h REQUIRED)  # io/exif_exposure.cc (libexif-dev)
find_package(yaml-cpp REQUIRED)  # io/rig_formats.cc: Kalibr camchains
find_package(Ceres REQUIRED)  # calib/: joint rig bundle adjustment (Ceres::ceres, PRIVATE)
if(HDR3D_WITH_PCL)
  find_package(PCL 1.10 REQUIRED COMPONENTS common io kdtree)
endif()

include(GNUInstallDirs)
configure_file(lib/hdr3d/core/version.h.in ${CMAKE_BINARY_DIR}/generated/hdr3d/core/version.h @ONLY)

add_subdirectory(lib)
add_subdirectory(tools)
if(HDR3D_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(HDR3D_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(HDR3D_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
if(HDR3D_SANITIZE)
  # The synthetic scene generator's ray caster (the test-data generator, which reads nothing from
  # outside: scene files are parsed and fuzzed in io/scene_io.cc) is built without sanitizers:
  # instrumented, it made the suite 20 times slower (docs/robustness.md).
  set(HDR3D_UNSANITIZED ${PROJECT_SOURCE_DIR}/lib/hdr3d/synth/scene.cc
      ${PROJECT_SOURCE_DIR}/lib/hdr3d/synth/simulate.cc)
  set(HDR3D_UNSANITIZED_DIRS lib)
  if(TARGET hdr3d_synth_driver)
    list(APPEND HDR3D_UNSANITIZED_DIRS tests/capture)
  endif()
  set_source_files_properties(${HDR3D_UNSANITIZED} DIRECTORY ${HDR3D_UNSANITIZED_DIRS}
                              PROPERTIES COMPILE_OPTIONS -fno-sanitize=all)
endif()

# Debian packages (docs/install.md): `cpack -G DEB` in the build tree writes hdr3d_<v>_<arch>.deb
# (the tools, man pages, bash completion, docs; run-time dependencies from dpkg-shlibdeps) and
# libhdr3d-dev_<v>_<arch>.deb (the static libraries, headers, CMake package and hdr3d.pc).
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME hdr3d)
set(CPACK_PACKAGE_VENDOR hdr3d)
set(CPACK_PACKAGE_CONTACT "hdr3d developers <hdr3d@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "3-D high dynamic range for depth cameras: HDR radiance, HDR depth, 7-D point clouds")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime dev)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME hdr3d)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_DEV_PACKAGE_NAME libhdr3d-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION libdevel)
# What hdr3dConfig.cmake's find_dependency calls and hdr3d.pc's Requires need.
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS
    "libopencv-dev, libeigen3-dev, libopenexr-dev, libceres-dev, libnanoflann-dev, pkg-config")
set(CPACK_DEBIAN_DEV_PACKAGE_SUGGESTS "libpcl-dev, libopenni2-dev, hdr3d")
set(CPACK_COMPONENT_RUNTIME_DESCRIPTION
    "command-line tools: calibrate, estimate-response, merge-depth, merge-image, merge-cloud, render, capture, ...")
set(CPACK_COMPONENT_DEV_DESCRIPTION "static library, headers, CMake package and pkg-config file")
include(CPack)
