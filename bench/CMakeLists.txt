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
