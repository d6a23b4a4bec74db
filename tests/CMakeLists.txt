include(GoogleTest)

set(HDR3D_DEV_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data/dev" CACHE PATH
    "Folder of real data sets the tests read when present (skipped cleanly when absent)")

function(hdr3d_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_compile_options(${name} PRIVATE ${HDR3D_WARNINGS} ${HDR3D_GLUE_OPTIONS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    HDR3D_DEV_DATA_DIR="${HDR3D_DEV_DATA_DIR}"
    HDR3D_TOOLS_DIR="${PROJECT_BINARY_DIR}/tools"
    HDR3D_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(${name} PRIVATE hdr3d GTest::gtest_main ${T_LIBS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

hdr3d_add_test(camera_test SOURCES camera/camera_model_test.cc
               LIBS opencv_calib3d)
hdr3d_add_test(depth_test SOURCES depth/depth_model_test.cc depth/merge_depth_test.cc
               depth/depth_filter_test.cc)
hdr3d_add_test(synth_test SOURCES synth/synth_test.cc LIBS opencv_calib3d opencv_imgproc)
find_package(OpenCV 4 REQUIRED COMPONENTS photo)
hdr3d_add_test(photometric_test
               SOURCES photometric/response_estimation_test.cc photometric/comparagram_test.cc
                       photometric/merge_radiance_test.cc photometric/tonemap_test.cc
                       photometric/cameras_test.cc photometric/plot_test.cc
               LIBS opencv_photo opencv_imgcodecs opencv_imgproc)
hdr3d_add_test(cloud_test SOURCES cloud/cloud_test.cc cloud/morton_kdtree_test.cc cloud/fuse_test.cc
               cloud/normals_test.cc cloud/voxel_test.cc
               LIBS opencv_calib3d)
hdr3d_add_test(cloud_tools_test SOURCES tools/cloud_tools_test.cc LIBS nlohmann_json::nlohmann_json)
add_dependencies(cloud_tools_test hdr3d-synth hdr3d-backproject hdr3d-merge-cloud)
hdr3d_add_test(eval_test SOURCES eval/score_test.cc eval/trajectory_test.cc
               LIBS nlohmann_json::nlohmann_json)
hdr3d_add_test(motion_test SOURCES motion/odometry_test.cc motion/warp_test.cc
               LIBS nlohmann_json::nlohmann_json)
add_dependencies(motion_test hdr3d-odometry hdr3d-synth hdr3d-rig hdr3d-score hdr3d-convert-depth
                 hdr3d-merge-depth hdr3d-merge-image hdr3d-backproject hdr3d-merge-cloud
                 hdr3d-convert-cloud hdr3d-render hdr3d-import)
hdr3d_add_test(calib_test SOURCES calib/calib_test.cc calib/calib_tool_test.cc
               LIBS nlohmann_json::nlohmann_json opencv_imgproc opencv_imgcodecs)
add_dependencies(calib_test hdr3d-calibrate)
add_dependencies(eval_test hdr3d-score hdr3d-synth)
hdr3d_add_test(render_test SOURCES render/render_test.cc render/render_tool_test.cc
               LIBS opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
add_dependencies(render_test hdr3d-render)
hdr3d_add_test(io_test
               SOURCES io/yaml_io_test.cc io/exr_io_test.cc io/image_io_test.cc
                       io/atomic_file_test.cc
               LIBS OpenEXR::OpenEXR opencv_imgcodecs)
if(HDR3D_WITH_PCL)
  hdr3d_add_test(ply_test SOURCES io/ply_io_test.cc io/pcd_io_test.cc
                 LIBS hdr3d_pcl ${PCL_IO_LIBRARIES} ${PCL_COMMON_LIBRARIES})
  target_include_directories(ply_test SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  hdr3d_add_test(tools_test SOURCES tools/tools_test.cc tools/vocabulary_test.cc tools/batch_test.cc
                 LIBS opencv_imgcodecs hdr3d_tool)
  hdr3d_add_test(response_tools_test SOURCES tools/response_tools_test.cc
                 LIBS nlohmann_json::nlohmann_json opencv_imgcodecs)
  add_dependencies(response_tools_test hdr3d-synth hdr3d-estimate-response hdr3d-comparagram
                   hdr3d-merge-depth hdr3d-merge-image hdr3d-tonemap)
  hdr3d_add_test(own_data_test SOURCES tools/own_data_test.cc LIBS opencv_imgcodecs opencv_imgproc)
  add_dependencies(own_data_test hdr3d-rig hdr3d-import hdr3d-groups hdr3d-merge-depth
                   hdr3d-backproject hdr3d-merge-cloud hdr3d-render
                   hdr3d-merge-image hdr3d-estimate-response)
  hdr3d_add_test(bag_import_test SOURCES tools/bag_import_test.cc
                 LIBS opencv_imgcodecs opencv_imgproc nlohmann_json::nlohmann_json)
  add_dependencies(bag_import_test hdr3d-import hdr3d-backproject)
  # Every tool: Vocabulary.* walks each one's --help.
  get_property(HDR3D_TOOLS GLOBAL PROPERTY HDR3D_TOOLS)
  add_dependencies(tools_test ${HDR3D_TOOLS})
endif()

# The shipped example files must stay valid for the current readers.
if(HDR3D_WITH_PCL)
  file(GLOB HDR3D_EXAMPLE_YAML ${PROJECT_SOURCE_DIR}/examples/*.yaml
       ${PROJECT_SOURCE_DIR}/examples/scenes/*.yaml)
  add_test(NAME examples_are_valid COMMAND hdr3d-info ${HDR3D_EXAMPLE_YAML})
endif()

add_subdirectory(capture)  # hdr3d-capture: unit tests, the OpenNI2 test driver, end-to-end runs

# examples/Makefile and examples/Snakefile over a small capture (docs/pipeline.md).
add_test(NAME pipeline_make_and_snakemake
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/pipeline/pipeline_test.sh ${PROJECT_BINARY_DIR}/tools
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(pipeline_make_and_snakemake PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# Every tool's --report against its JSON Schema (docs/schemas/).
add_test(NAME report_schemas
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/report_schemas_test.py
                 ${PROJECT_BINARY_DIR}/tools ${PROJECT_SOURCE_DIR})
set_tests_properties(report_schemas PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# Robustness (docs/robustness.md): fuzz regressions, every tool's bad inputs, interrupts.
if(HDR3D_WITH_PCL)
  include(${CMAKE_CURRENT_SOURCE_DIR}/robustness/robustness.cmake)
endif()

# The library's layering (docs/architecture.md): no algorithm module includes io/, no public
# header or tool includes an internal header.
add_test(NAME layering COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-layering)

# Installation and packaging (docs/install.md): cmake --install into a scratch prefix and a
# program built against it (find_package and pkg-config), man pages, completion; cpack -G DEB.
# Both need the whole build (the tools, the man pages), so they run after every other test.
if(HDR3D_SANITIZE)
  set(HDR3D_CONSUMER_FLAGS "-fsanitize=address,undefined")
endif()
add_test(NAME install_and_consume
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/install_test.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} "${HDR3D_CONSUMER_FLAGS}")
add_test(NAME debian_packages
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/package_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(install_and_consume debian_packages PROPERTIES
                     TIMEOUT 600 SKIP_RETURN_CODE 77 RESOURCE_LOCK install_tree)
