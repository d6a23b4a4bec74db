# Thin executables: parse options, call the library, write outputs.
add_library(hdr3d_tool STATIC common/tool.cc)
target_include_directories(hdr3d_tool PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(hdr3d_tool PRIVATE ${HDR3D_WARNINGS})
target_link_libraries(hdr3d_tool PUBLIC hdr3d CLI11::CLI11 nlohmann_json::nlohmann_json)

function(hdr3d_add_tool name)
  add_executable(${name} ${name}.cc)
  target_compile_options(${name} PRIVATE ${HDR3D_WARNINGS})
  target_link_libraries(${name} PRIVATE hdr3d_tool ${ARGN})
endfunction()

hdr3d_add_tool(hdr3d-convert-depth)
hdr3d_add_tool(hdr3d-synth)
hdr3d_add_tool(hdr3d-score)
if(HDR3D_WITH_PCL)
  hdr3d_add_tool(hdr3d-info hdr3d_pcl)
  hdr3d_add_tool(hdr3d-convert-cloud hdr3d_pcl)
endif()
