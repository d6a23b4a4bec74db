add_executable(hdr3d_bench foundation_bench.cc)
target_compile_options(hdr3d_bench PRIVATE ${HDR3D_WARNINGS})
target_link_libraries(hdr3d_bench PRIVATE hdr3d benchmark::benchmark)
