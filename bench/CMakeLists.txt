add_executable(hdr3d_bench foundation_bench.cc synth_bench.cc response_bench.cc calib_bench.cc
               cloud_bench.cc pipeline_bench.cc render_bench.cc merge_bench.cc capture_bench.cc)
target_compile_options(hdr3d_bench PRIVATE ${HDR3D_WARNINGS})
target_compile_definitions(hdr3d_bench PRIVATE HDR3D_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(hdr3d_bench PRIVATE hdr3d benchmark::benchmark opencv_photo opencv_imgcodecs)
target_link_libraries(hdr3d_bench PRIVATE nanoflann::nanoflann)  # cloud_bench.cc reference search
