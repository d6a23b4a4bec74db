# The hdr3d library: all algorithms and all file I/O. No tool logic, no printing.
add_library(hdr3d STATIC
  hdr3d/core/error.cc
  hdr3d/camera/camera_model.cc
  hdr3d/camera/rig.cc
  hdr3d/camera/rgbd_presets.cc
  hdr3d/camera/fast_projector.cc
  hdr3d/photometric/response.cc
  hdr3d/photometric/radiance_image.cc
  hdr3d/photometric/response_estimation.cc
  hdr3d/photometric/response_fit.cc
  hdr3d/photometric/full_well.cc
  hdr3d/photometric/noise_fit.cc
  hdr3d/photometric/response_table.cc
  hdr3d/photometric/response_diagnostics.cc
  hdr3d/photometric/white_balance.cc
  hdr3d/photometric/response_pipeline.cc
  hdr3d/photometric/comparagram.cc
  hdr3d/photometric/merge_radiance.cc
  hdr3d/photometric/clipping.cc
  hdr3d/photometric/tonemap.cc
  hdr3d/photometric/plot_axes.cc
  hdr3d/photometric/colour_map.cc
  hdr3d/depth/depth_model.cc
  hdr3d/depth/depth_map.cc
  hdr3d/depth/depth_model_fit.cc
  hdr3d/depth/merge_depth.cc
  hdr3d/depth/depth_filter.cc
  hdr3d/cloud/point_cloud7.cc
  hdr3d/cloud/cloud_ops.cc
  hdr3d/cloud/backproject.cc
  hdr3d/cloud/register_colour.cc
  hdr3d/cloud/merge_cloud.cc
  hdr3d/cloud/merge_cloud_kernels.cc
  hdr3d/cloud/fuse_clouds.cc
  hdr3d/cloud/merge_pipeline.cc
  hdr3d/cloud/multiview_registration.cc
  hdr3d/cloud/morton_kdtree.cc
  hdr3d/cloud/icp.cc
  hdr3d/motion/rgbd_odometry.cc
  hdr3d/motion/warp.cc
  hdr3d/cloud/normals.cc
  hdr3d/cloud/reference.cc
  hdr3d/render/render.cc
  hdr3d/render/fill_holes.cc
  hdr3d/render/render_kernels.cc
  hdr3d/render/reference.cc
  hdr3d/render/orbit.cc
  hdr3d/io/atomic_file.cc
  hdr3d/io/yaml_io.cc
  hdr3d/io/yaml_detail.cc
  hdr3d/io/exr_io.cc
  hdr3d/io/ply_io.cc
  hdr3d/io/image_io.cc
  hdr3d/io/scene_io.cc
  hdr3d/io/frame_io.cc
  hdr3d/io/capture_layout.cc
  hdr3d/io/capture_frame_writer.cc
  hdr3d/io/depth_image_format.cc
  hdr3d/io/response_inputs.cc
  hdr3d/io/camera_formats.cc
  hdr3d/io/rig_formats.cc
  hdr3d/io/exif_exposure.cc
  hdr3d/io/rosbag.cc
  hdr3d/io/synth_capture_writer.cc
  hdr3d/synth/colour_curve.cc
  hdr3d/synth/scene.cc
  hdr3d/synth/simulate.cc
  hdr3d/synth/boards.cc
  hdr3d/synth/rig_capture.cc
  hdr3d/eval/score.cc
  hdr3d/eval/trajectory.cc
  hdr3d/calib/checkerboard.cc
  hdr3d/calib/intrinsics.cc
  hdr3d/calib/bundle_adjust.cc
  hdr3d/calib/rig_calibration.cc
  hdr3d/calib/residual_plot.cc
  hdr3d/calib/calibration_input.cc
  hdr3d/calib/calibration_run.cc
  hdr3d/capture/exposure_sequence.cc
  hdr3d/capture/frame_pairing.cc
  hdr3d/capture/capture_controller.cc
  hdr3d/capture/oni_frame_log.cc
  hdr3d/capture/exposure_groups.cc
  hdr3d/capture/dataset_lists.cc
  hdr3d/capture/ros_messages.cc
  hdr3d/capture/bag_import.cc
  hdr3d/capture/recording_index.cc
  hdr3d/capture/recording_writer.cc
  hdr3d/capture/recording_session.cc
  hdr3d/capture/nominal_rig.cc
)
target_include_directories(hdr3d PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_options(hdr3d PRIVATE ${HDR3D_WARNINGS})
# The merge's scorer (merge_cloud_kernels.cc) vectorises only when GCC may evaluate sqrt and
# division unconditionally (no errno, no FP traps: hdr3d never enables either). Values are
# unchanged: IEEE sqrt and division are correctly rounded in every lane. -ffp-contract=off keeps
# FMA out of the files with AVX2/SSE2 clones even where the user's flags allow it (-march=native),
# so that vector and scalar code, and both clones, perform the same operations.
set_source_files_properties(hdr3d/cloud/merge_cloud_kernels.cc PROPERTIES
  COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math;-ffp-contract=off")
set_source_files_properties(hdr3d/camera/fast_projector.cc hdr3d/cloud/backproject.cc
  hdr3d/cloud/register_colour.cc hdr3d/render/fill_holes.cc hdr3d/render/render_kernels.cc
  hdr3d/cloud/merge_cloud.cc hdr3d/cloud/morton_kdtree.cc hdr3d/render/render.cc PROPERTIES
  COMPILE_OPTIONS "-ffp-contract=off")
target_link_libraries(hdr3d
  PUBLIC Eigen3::Eigen opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs OpenEXR::OpenEXR)
target_link_libraries(hdr3d PRIVATE nanoflann::nanoflann)  # eval/score.cc KD-trees
target_link_libraries(hdr3d PRIVATE nlohmann_json::nlohmann_json)  # io/camera_formats.cc: Open3D JSON
# calib/: checkerboard detection and Zhang calibration (OpenCV), joint refinement (Ceres; kept
# out of the public headers).
target_link_libraries(hdr3d PRIVATE opencv_calib3d Ceres::ceres)
target_link_libraries(hdr3d PRIVATE opencv_photo)  # tonemap.cc: OpenCV tonemap operators
# io/rosbag.cc: a ROS bag's bz2 and lz4 chunks.
# Plain library names, so that the installed static library's users need no extra targets.
target_link_libraries(hdr3d PRIVATE bz2 lz4)
# io/rig_formats.cc: Kalibr's camchain YAML (block sequences OpenCV's YAML reader refuses).
target_link_libraries(hdr3d PRIVATE yaml-cpp)
# io/exif_exposure.cc: photos' EXIF exposure time, aperture and ISO.
target_link_libraries(hdr3d PRIVATE exif)

# PCD support through PCL, split out so that only tools reading PCD link PCL (and its ~35 VTK
# libraries, ~90 ms process start-up).
if(HDR3D_WITH_PCL)
  add_library(hdr3d_pcl STATIC hdr3d/io/pcd_io.cc)
  target_compile_options(hdr3d_pcl PRIVATE ${HDR3D_WARNINGS})
  target_include_directories(hdr3d_pcl SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(hdr3d_pcl PRIVATE ${PCL_DEFINITIONS})
  target_link_libraries(hdr3d_pcl PUBLIC hdr3d PRIVATE ${PCL_COMMON_LIBRARIES} ${PCL_IO_LIBRARIES})
endif()

# OpenNI2 device capture for hdr3d-capture, split out so that only that tool links libOpenNI2.
include(${CMAKE_CURRENT_SOURCE_DIR}/hdr3d/capture/openni2/openni2.cmake)

# cmake --install: the libraries, public headers, hdr3d::hdr3d and its config, hdr3d.pc.
include(${CMAKE_CURRENT_SOURCE_DIR}/install.cmake)
