# libFuzzer targets for every reader of outside data (docs/robustness.md). Configure a separate
# tree with clang:
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=Release \
#     -DHDR3D_BUILD_FUZZERS=ON -DHDR3D_BUILD_TESTS=OFF -DHDR3D_BUILD_BENCHMARKS=OFF
#   cmake --build build-fuzz --target hdr3d_fuzzers
# and run them with scripts/fuzz. Only the library sources the readers need are compiled here,
# instrumented for coverage, ASan and UBSan; OpenCV, OpenEXR and PCL are not instrumented (their
# memory errors are still caught when they write through our buffers or crash).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "HDR3D_BUILD_FUZZERS needs clang: configure with CC=clang CXX=clang++")
endif()

# -O1 and line tables, as libFuzzer's documentation builds its targets (`-g -O1`): a third less
# compile time than Release's -O3 with full debug information, and reports keep file and line.
set(HDR3D_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
    -fno-omit-frame-pointer -O1 -gline-tables-only)
set(HDR3D_FUZZ_LINK_FLAGS -fsanitize=fuzzer,address,undefined)

# The readers and what they call (validation of the types they return), nothing else.
set(HDR3D_FUZZ_LIB_SOURCES
    core/error.cc camera/camera_model.cc camera/rig.cc photometric/response.cc
    photometric/radiance_image.cc photometric/response_estimation.cc photometric/response_fit.cc
    photometric/full_well.cc photometric/noise_fit.cc photometric/response_table.cc
    photometric/response_diagnostics.cc photometric/white_balance.cc photometric/plot_axes.cc
    io/yaml_detail.cc
    depth/depth_model.cc
    depth/depth_map.cc cloud/point_cloud7.cc synth/colour_curve.cc synth/scene.cc
    capture/recording_index.cc
    capture/oni_frame_log.cc capture/capture_controller.cc capture/frame_pairing.cc
    capture/exposure_sequence.cc io/atomic_file.cc io/yaml_io.cc io/exr_io.cc io/ply_io.cc
    io/image_io.cc io/depth_image_format.cc io/scene_io.cc io/frame_io.cc io/camera_formats.cc
    io/rosbag.cc capture/ros_messages.cc io/rig_formats.cc io/exif_exposure.cc
    # The numeric target's merges, renderer and tonemaps (parsers_numeric.cc).
    camera/fast_projector.cc cloud/merge_pipeline.cc cloud/merge_cloud.cc
    cloud/merge_cloud_kernels.cc cloud/fuse_clouds.cc cloud/morton_kdtree.cc
    cloud/multiview_registration.cc cloud/icp.cc cloud/cloud_ops.cc render/render.cc
    render/render_kernels.cc
    render/fill_holes.cc photometric/tonemap.cc depth/merge_depth.cc)
list(TRANSFORM HDR3D_FUZZ_LIB_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/lib/hdr3d/)
add_library(hdr3d_fuzz_lib STATIC ${HDR3D_FUZZ_LIB_SOURCES})
target_include_directories(hdr3d_fuzz_lib PUBLIC ${PROJECT_SOURCE_DIR}/lib
                           ${CMAKE_BINARY_DIR}/generated)
target_compile_options(hdr3d_fuzz_lib PUBLIC ${HDR3D_FUZZ_FLAGS})
# One build of the hot kernels (clang does not clone function templates; core/target_clones.h).
target_compile_definitions(hdr3d_fuzz_lib PRIVATE HDR3D_NO_CLONES)
target_link_libraries(hdr3d_fuzz_lib PUBLIC Eigen3::Eigen opencv_core opencv_imgproc
                      opencv_imgcodecs opencv_photo OpenEXR::OpenEXR Ceres::ceres
                      nlohmann_json::nlohmann_json bz2 lz4 yaml-cpp exif)

set(HDR3D_FUZZ_TARGETS
    ply rig_yaml response_yaml depth_model_yaml virtual_camera_yaml frame_yaml scene_yaml
    boards_yaml recording_yaml oni_log_yaml exposure_list depth_exr radiance_exr depth_image
    colour_image numeric camera_file ros_bag)

# What each target does with an input (shared with the ctest regression test).
add_library(hdr3d_fuzz_parsers STATIC parsers.cc parsers_numeric.cc)
target_compile_options(hdr3d_fuzz_parsers PRIVATE ${HDR3D_WARNINGS})
target_include_directories(hdr3d_fuzz_parsers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hdr3d_fuzz_parsers PUBLIC hdr3d_fuzz_lib)

function(hdr3d_add_fuzzer name)
  add_executable(fuzz_${name} fuzz_main.cc ${ARGN})
  target_compile_options(fuzz_${name} PRIVATE ${HDR3D_WARNINGS})
  target_compile_definitions(fuzz_${name} PRIVATE HDR3D_FUZZ_TARGET="${name}")
  target_link_options(fuzz_${name} PRIVATE ${HDR3D_FUZZ_LINK_FLAGS})
  target_link_libraries(fuzz_${name} PRIVATE hdr3d_fuzz_parsers)
  set(HDR3D_FUZZERS ${HDR3D_FUZZERS} fuzz_${name} PARENT_SCOPE)
endfunction()

foreach(name ${HDR3D_FUZZ_TARGETS})
  hdr3d_add_fuzzer(${name})
endforeach()

if(HDR3D_WITH_PCL)
  hdr3d_add_fuzzer(pcd parsers_pcd.cc ${PROJECT_SOURCE_DIR}/lib/hdr3d/io/pcd_io.cc)
  target_compile_definitions(fuzz_pcd PRIVATE HDR3D_FUZZ_WITH_PCD ${PCL_DEFINITIONS})
  target_include_directories(fuzz_pcd SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(fuzz_pcd PRIVATE ${PCL_COMMON_LIBRARIES} ${PCL_IO_LIBRARIES})
endif()

add_custom_target(hdr3d_fuzzers DEPENDS ${HDR3D_FUZZERS})

# The seed corpus writer (scripts/fuzz runs it; not a fuzzer).
add_executable(hdr3d_fuzz_seeds make_seeds.cc)
target_compile_options(hdr3d_fuzz_seeds PRIVATE ${HDR3D_WARNINGS})
target_link_options(hdr3d_fuzz_seeds PRIVATE -fsanitize=address,undefined)
target_link_libraries(hdr3d_fuzz_seeds PRIVATE hdr3d_fuzz_lib)
add_dependencies(hdr3d_fuzzers hdr3d_fuzz_seeds)
