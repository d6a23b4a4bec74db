# hdr3d-capture tests (docs/capture.md). capture_test: the device-independent core (sequencer,
# pairing, bounded queue, writer, index, .oni side-car), no OpenNI. capture_tool_test: hdr3d-capture
# end to end through the real libOpenNI2 and the project's test driver, found in the build tree
# only (nothing is installed system-wide).

hdr3d_add_test(capture_test SOURCES capture_test.cc capture_session_test.cc exposure_groups_test.cc LIBS opencv_imgcodecs)
target_include_directories(capture_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)

if(TARGET hdr3d_openni2)
  # The OpenNI2 runtime folder of the build tree: libOpenNI2.so.0, a link to the system's, with
  # OpenNI2/Drivers beside it. libOpenNI2 loads the drivers matching lib*.so.0 in
  # <folder of libOpenNI2.so.0>/OpenNI2/Drivers (Debian's /etc/openni2/OpenNI.ini leaves the
  # repository at that default), so LD_LIBRARY_PATH=${HDR3D_OPENNI2_RUNTIME} makes a process load
  # exactly this driver and the stock OniFile (.oni playback) driver, not the stock hardware or
  # Dummy drivers.
  set(HDR3D_OPENNI2_RUNTIME ${PROJECT_BINARY_DIR}/openni2)
  file(MAKE_DIRECTORY ${HDR3D_OPENNI2_RUNTIME}/OpenNI2/Drivers)
  file(CREATE_LINK ${HDR3D_OPENNI2_LIBRARY_REAL} ${HDR3D_OPENNI2_RUNTIME}/libOpenNI2.so.0 SYMBOLIC)
  get_filename_component(HDR3D_OPENNI2_SYSTEM_DIR ${HDR3D_OPENNI2_LIBRARY_REAL} DIRECTORY)
  set(HDR3D_ONIFILE ${HDR3D_OPENNI2_SYSTEM_DIR}/OpenNI2/Drivers/libOniFile.so.0)
  if(EXISTS ${HDR3D_ONIFILE})
    file(CREATE_LINK ${HDR3D_ONIFILE} ${HDR3D_OPENNI2_RUNTIME}/OpenNI2/Drivers/libOniFile.so.0
         SYMBOLIC)
  else()
    message(STATUS "libOniFile.so.0 not found beside ${HDR3D_OPENNI2_LIBRARY_REAL}: the .oni "
                   "playback tests will fail")
  endif()

  # The test driver. It is a shared library and libhdr3d.a is not position independent, so it
  # compiles its own copy of the library code it uses, with hidden symbols.
  set(HDR3D_DRIVER_LIB_SOURCES
      core/error.cc camera/camera_model.cc camera/rig.cc depth/depth_model.cc depth/depth_map.cc
      photometric/response.cc photometric/response_table.cc cloud/point_cloud7.cc
      io/atomic_file.cc io/yaml_io.cc
      io/yaml_detail.cc
      io/scene_io.cc synth/colour_curve.cc synth/scene.cc synth/simulate.cc)
  list(TRANSFORM HDR3D_DRIVER_LIB_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/lib/hdr3d/)
  add_library(hdr3d_synth_driver SHARED driver/synth_driver.cc ${HDR3D_DRIVER_LIB_SOURCES})
  set_target_properties(hdr3d_synth_driver PROPERTIES
    OUTPUT_NAME Hdr3dSynth PREFIX lib SUFFIX .so.0
    LIBRARY_OUTPUT_DIRECTORY ${HDR3D_OPENNI2_RUNTIME}/OpenNI2/Drivers
    POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  target_compile_options(hdr3d_synth_driver PRIVATE ${HDR3D_WARNINGS})
  target_include_directories(hdr3d_synth_driver PRIVATE ${PROJECT_SOURCE_DIR}/lib
                             ${CMAKE_BINARY_DIR}/generated)
  target_include_directories(hdr3d_synth_driver SYSTEM PRIVATE ${HDR3D_OPENNI2_INCLUDE_DIR})
  target_link_libraries(hdr3d_synth_driver PRIVATE Eigen3::Eigen opencv_core opencv_imgproc
                        opencv_imgcodecs OpenEXR::OpenEXR)
  # -z nodelete: OpenNI2 unloads its drivers at shutdown; kept loaded, a sanitizer report can
  # name their frames.
  target_link_options(hdr3d_synth_driver PRIVATE -Wl,--no-undefined -Wl,--as-needed -Wl,-z,nodelete)

  hdr3d_add_test(capture_tool_test SOURCES capture_tool_test.cc
                 LIBS nlohmann_json::nlohmann_json opencv_imgcodecs)
  target_include_directories(capture_tool_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(capture_tool_test PRIVATE
    HDR3D_OPENNI2_RUNTIME="${HDR3D_OPENNI2_RUNTIME}")
  add_dependencies(capture_tool_test hdr3d-capture hdr3d_synth_driver hdr3d-synth
                   hdr3d-merge-depth hdr3d-groups hdr3d-merge-image hdr3d-backproject
                   hdr3d-merge-cloud hdr3d-render)
endif()
