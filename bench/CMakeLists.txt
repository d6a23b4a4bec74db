add_executable(hdr3d_bench foundation_bench.cc synth_bench.cc response_bench.cc calib_bench.cc
               cloud_bench.cc pipeline_bench.cc render_bench.cc merge_bench.cc capture_bench.cc)
target_compile_options(hdr3d_bench PRIVATE ${HDR3D_WARNINGS} ${HDR3D_GLUE_OPTIONS})
target_compile_definitions(hdr3d_bench PRIVATE HDR3D_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(hdr3d_bench PRIVATE hdr3d benchmark::benchmark opencv_photo opencv_imgcodecs)
target_link_libraries(hdr3d_bench PRIVATE nanoflann::nanoflann)  # cloud_bench.cc reference search
if(HDR3D_WITH_PCL)
  # The PCL KdTreeFLANN reference of the k-d merge (only this file includes PCL).
  target_sources(hdr3d_bench PRIVATE pcl_reference_bench.cc)
  target_include_directories(hdr3d_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(hdr3d_bench PRIVATE ${PCL_DEFINITIONS})
  target_link_libraries(hdr3d_bench PRIVATE ${PCL_KDTREE_LIBRARIES})
endif()

# RGB-D odometry (issue 24) against Open3D's C++ ComputeRGBDOdometry in the same process, when
# Open3D's C++ library (libopen3d-dev) is found (not in the sanitizer tree); alone otherwise.
add_executable(hdr3d_odometry_bench odometry_bench.cc)
target_compile_options(hdr3d_odometry_bench PRIVATE ${HDR3D_WARNINGS} ${HDR3D_GLUE_OPTIONS})
target_compile_definitions(hdr3d_odometry_bench PRIVATE HDR3D_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(hdr3d_odometry_bench PRIVATE hdr3d benchmark::benchmark_main)
find_package(Open3D QUIET)
find_package(OpenMP QUIET COMPONENTS CXX)
if(Open3D_FOUND AND OpenMP_CXX_FOUND AND NOT HDR3D_SANITIZE)
  target_compile_definitions(hdr3d_odometry_bench PRIVATE HDR3D_BENCH_OPEN3D)
  target_link_libraries(hdr3d_odometry_bench PRIVATE Open3D::Open3D OpenMP::OpenMP_CXX)
endif()

# The in-process reference of bench/pipeline: the Makefile's chain over a capture in one process.
add_executable(hdr3d_inprocess_chain inprocess_chain.cc)
target_compile_options(hdr3d_inprocess_chain PRIVATE ${HDR3D_WARNINGS} ${HDR3D_GLUE_OPTIONS})
target_link_libraries(hdr3d_inprocess_chain PRIVATE hdr3d nlohmann_json::nlohmann_json)
if(HDR3D_BUILD_TESTS)
  # bench/pipeline on 2 groups: every runner writes the in-process chain's final files byte for
  # byte (the speed goals are measured by running bench/pipeline itself, not in the suite).
  add_test(NAME pipeline_bench_smoke
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/pipeline --smoke --no-snakemake
                   --build ${PROJECT_BINARY_DIR})
  set_tests_properties(pipeline_bench_smoke PROPERTIES TIMEOUT 600)
endif()
