# hdr3d_openni2: the OpenNI2 side of hdr3d-capture (lib/hdr3d/capture/openni2/), split out like
# hdr3d_pcl so that only that tool links libOpenNI2. Included from lib/CMakeLists.txt.
#
# Debian's libopenni2.pc says libdir=/usr/lib although the library lives in the multiarch folder,
# so the library is found directly. Sets HDR3D_OPENNI2_LIBRARY_REAL (the real libOpenNI2.so.0,
# beside which OpenNI2/Drivers holds the stock drivers) for the test driver's build folder
# (tests/capture/CMakeLists.txt).
find_path(HDR3D_OPENNI2_INCLUDE_DIR OpenNI.h PATH_SUFFIXES openni2)
find_library(HDR3D_OPENNI2_LIBRARY NAMES OpenNI2)
if(HDR3D_OPENNI2_INCLUDE_DIR AND HDR3D_OPENNI2_LIBRARY)
  add_library(hdr3d_openni2 STATIC ${CMAKE_CURRENT_LIST_DIR}/openni2_device.cc
              ${CMAKE_CURRENT_LIST_DIR}/frame_pump.cc ${CMAKE_CURRENT_LIST_DIR}/live_recording.cc)
  target_compile_options(hdr3d_openni2 PRIVATE ${HDR3D_WARNINGS})
  target_include_directories(hdr3d_openni2 SYSTEM PRIVATE ${HDR3D_OPENNI2_INCLUDE_DIR})
  target_link_libraries(hdr3d_openni2 PUBLIC hdr3d ${HDR3D_OPENNI2_LIBRARY} PRIVATE opencv_imgproc)
  get_filename_component(HDR3D_OPENNI2_LIBRARY_REAL ${HDR3D_OPENNI2_LIBRARY} REALPATH)
  set(HDR3D_OPENNI2_LIBRARY_REAL ${HDR3D_OPENNI2_LIBRARY_REAL} CACHE INTERNAL "")
else()
  message(STATUS "OpenNI2 (libopenni2-dev) not found: hdr3d-capture is not built")
endif()
