# Thin executables: parse options, call the library, write outputs.
add_library(hdr3d_tool STATIC common/tool.cc common/cli.cc)
target_sources(hdr3d_tool PRIVATE common/merge_cloud_report.cc common/response_report.cc)
target_include_directories(hdr3d_tool PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(hdr3d_tool PRIVATE ${HDR3D_WARNINGS} ${HDR3D_GLUE_OPTIONS})
target_link_libraries(hdr3d_tool PUBLIC hdr3d nlohmann_json::nlohmann_json PRIVATE CLI11::CLI11)

function(hdr3d_add_tool name)
  add_executable(${name} ${name}.cc)
  target_compile_options(${name} PRIVATE ${HDR3D_WARNINGS} ${HDR3D_GLUE_OPTIONS})
  target_link_libraries(${name} PRIVATE hdr3d_tool ${ARGN})
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
  set_property(GLOBAL APPEND PROPERTY HDR3D_TOOLS ${name})
endfunction()

hdr3d_add_tool(hdr3d-convert-depth)
hdr3d_add_tool(hdr3d-synth)
hdr3d_add_tool(hdr3d-score)
hdr3d_add_tool(hdr3d-estimate-response)
hdr3d_add_tool(hdr3d-comparagram)
hdr3d_add_tool(hdr3d-merge-depth)
hdr3d_add_tool(hdr3d-merge-image)
hdr3d_add_tool(hdr3d-odometry)
hdr3d_add_tool(hdr3d-tonemap)
hdr3d_add_tool(hdr3d-calibrate)
target_sources(hdr3d-calibrate PRIVATE common/calib_report.cc)
hdr3d_add_tool(hdr3d-backproject)
hdr3d_add_tool(hdr3d-merge-cloud)
hdr3d_add_tool(hdr3d-render)
hdr3d_add_tool(hdr3d-colourmap)
hdr3d_add_tool(hdr3d-groups)
hdr3d_add_tool(hdr3d-rig)
hdr3d_add_tool(hdr3d-import)
if(HDR3D_WITH_PCL)
  hdr3d_add_tool(hdr3d-info hdr3d_pcl)
  hdr3d_add_tool(hdr3d-convert-cloud hdr3d_pcl)
endif()
if(TARGET hdr3d_openni2)  # OpenNI2 found (lib/hdr3d/capture/openni2/openni2.cmake)
  hdr3d_add_tool(hdr3d-capture hdr3d_openni2)
  target_sources(hdr3d-capture PRIVATE common/capture_report.cc)
endif()

# Installed beside the tools (the "runtime" component, the hdr3d package; docs/install.md): a
# man page per tool made from its --help and --version by help2man, bash completion (options
# and choices read from --help at completion time), and the documentation.
get_property(HDR3D_TOOLS GLOBAL PROPERTY HDR3D_TOOLS)
list(JOIN HDR3D_TOOLS " " HDR3D_TOOL_LIST)
configure_file(completion/hdr3d.bash.in ${CMAKE_CURRENT_BINARY_DIR}/completion/hdr3d @ONLY)
foreach(tool IN LISTS HDR3D_TOOLS)
  # bash-completion loads completions/<command> on first use; each file registers all tools.
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/completion/hdr3d RENAME ${tool}
          DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions COMPONENT runtime)
endforeach()

find_program(HDR3D_HELP2MAN help2man)
if(HDR3D_HELP2MAN)
  set(man_pages)
  foreach(tool IN LISTS HDR3D_TOOLS)
    set(page ${CMAKE_CURRENT_BINARY_DIR}/man/${tool}.1)
    add_custom_command(
      OUTPUT ${page}
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/man/make-man ${HDR3D_HELP2MAN} $<TARGET_FILE:${tool}>
              ${CMAKE_CURRENT_SOURCE_DIR}/man/hdr3d.h2m ${page}
      DEPENDS ${tool} ${CMAKE_CURRENT_SOURCE_DIR}/man/make-man
              ${CMAKE_CURRENT_SOURCE_DIR}/man/hdr3d.h2m
      COMMENT "Man page ${tool}.1" VERBATIM)
    list(APPEND man_pages ${page})
  endforeach()
  add_custom_target(hdr3d_man_pages ALL DEPENDS ${man_pages})
  install(FILES ${man_pages} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 COMPONENT runtime)
else()
  message(STATUS "help2man not found: no man pages (scripts/install-deps installs it)")
endif()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}
        COMPONENT runtime)
