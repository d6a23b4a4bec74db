# What `cmake --install` puts in place for users of the library (docs/install.md): libhdr3d.a
# (+ libhdr3d_pcl.a, libhdr3d_openni2.a where built), the public headers (every lib/hdr3d/**.h
# but lib/internal-headers.txt) with the generated version.h, the exported targets hdr3d::hdr3d,
# hdr3d::pcl and hdr3d::openni2 with hdr3dConfig.cmake, and hdr3d.pc. All in the "dev"
# component (the libhdr3d-dev package); the tools are the "runtime" one (tools/CMakeLists.txt).
# Included from lib/CMakeLists.txt.
include(CMakePackageConfigHelpers)

set(HDR3D_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/hdr3d)

install(TARGETS hdr3d EXPORT hdr3dTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        COMPONENT dev)
install(EXPORT hdr3dTargets NAMESPACE hdr3d:: DESTINATION ${HDR3D_CMAKE_DIR} COMPONENT dev)
if(TARGET hdr3d_pcl)
  set_target_properties(hdr3d_pcl PROPERTIES EXPORT_NAME pcl)
  install(TARGETS hdr3d_pcl EXPORT hdr3dPclTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          COMPONENT dev)
  install(EXPORT hdr3dPclTargets NAMESPACE hdr3d:: DESTINATION ${HDR3D_CMAKE_DIR} COMPONENT dev)
endif()
if(TARGET hdr3d_openni2)
  set_target_properties(hdr3d_openni2 PROPERTIES EXPORT_NAME openni2)
  install(TARGETS hdr3d_openni2 EXPORT hdr3dOpenNI2Targets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev)
  install(EXPORT hdr3dOpenNI2Targets NAMESPACE hdr3d:: DESTINATION ${HDR3D_CMAKE_DIR}
          COMPONENT dev)
endif()

# Public headers: all but the internal ones (one list, shared with scripts/check-layering).
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/internal-headers.txt HDR3D_INTERNAL_HEADERS
     REGEX "^[^#].*\\.h$")
file(GLOB_RECURSE HDR3D_ALL_HEADERS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hdr3d/*.h)
foreach(header IN LISTS HDR3D_ALL_HEADERS)
  if(NOT header IN_LIST HDR3D_INTERNAL_HEADERS)
    get_filename_component(dir ${header} DIRECTORY)
    install(FILES ${header} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/${dir} COMPONENT dev)
  endif()
endforeach()
install(FILES ${CMAKE_BINARY_DIR}/generated/hdr3d/core/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/hdr3d/core COMPONENT dev)

configure_package_config_file(${CMAKE_CURRENT_SOURCE_DIR}/hdr3dConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/hdr3dConfig.cmake
                              INSTALL_DESTINATION ${HDR3D_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/hdr3dConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/hdr3dConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/hdr3dConfigVersion.cmake
        DESTINATION ${HDR3D_CMAKE_DIR} COMPONENT dev)

# pkg-config: relocatable (prefix from the .pc file's own place). libhdr3d is static, so what
# it links privately is in Libs (the shared libraries resolve their own dependencies).
file(RELATIVE_PATH HDR3D_PC_TO_PREFIX /prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig /prefix)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/hdr3d.pc.in ${CMAKE_CURRENT_BINARY_DIR}/hdr3d.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/hdr3d.pc
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig COMPONENT dev)
