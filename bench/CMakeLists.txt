add_executable(hdr3d_bench foundation_bench.cc synth_bench.cc response_bench.cc calib_bench.cc
               cloud_bench.cc pipeline_bench.cc render_bench.cc merge_bench.cc capture_bench.cc)
target_compile_options(hdr3d_bench PRIVATE ${HDR3D_WARNINGS})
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

# The in-process reference of bench/pipeline: the Makefile's chain over a capture in one process.
add_executable(hdr3d_inprocess_chain inprocess_chain.cc)
target_compile_options(hdr3d_inprocess_chain PRIVATE ${HDR3D_WARNINGS})
target_link_libraries(hdr3d_inprocess_chain PRIVATE hdr3d nlohmann_json::nlohmann_json)
if(HDR3D_BUILD_TESTS)
  # bench/pipeline on 2 groups: every runner writes the in-process chain's final files byte for
  # byte (the speed goals are measured by running bench/pipeline itself, not in the suite).
  add_test(NAME pipeline_bench_smoke
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/pipeline --smoke --no-snakemake
                   --build ${PROJECT_BINARY_DIR})
  set_tests_properties(pipeline_bench_smoke PROPERTIES TIMEOUT 600)
endif()
