# Robustness tests (docs/robustness.md), included from tests/CMakeLists.txt when PCL is on.

# Every input the fuzzers found (fuzz/regressions/) and every hand-made bad input
# (tests/bad-inputs/) through the fuzz targets' own functions (fuzz/parsers.cc).
hdr3d_add_test(fuzz_regressions_test
               SOURCES robustness/fuzz_regressions_test.cc ${PROJECT_SOURCE_DIR}/fuzz/parsers.cc
                       ${PROJECT_SOURCE_DIR}/fuzz/parsers_numeric.cc
                       ${PROJECT_SOURCE_DIR}/fuzz/parsers_pcd.cc
               LIBS hdr3d_pcl ${CMAKE_DL_LIBS})
target_include_directories(fuzz_regressions_test PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)

# The bad-input corpus against every tool's command line, and interrupt safety.
hdr3d_add_test(tool_robustness_test
               SOURCES robustness/bad_inputs_test.cc robustness/interrupt_test.cc
               LIBS opencv_imgcodecs)
add_dependencies(tool_robustness_test hdr3d-convert-depth hdr3d-info hdr3d-convert-cloud
                 hdr3d-synth hdr3d-score hdr3d-estimate-response hdr3d-comparagram
                 hdr3d-calibrate hdr3d-merge-depth hdr3d-merge-image hdr3d-tonemap
                 hdr3d-backproject hdr3d-merge-cloud hdr3d-render)

# Arithmetic on extreme finite input (certainty and light near 3.4e38, exposures 1e+-300, stray
# truth pixels, uniform and one-pixel images): the library stages and the tools (issue 27).
hdr3d_add_test(numeric_extremes_test SOURCES robustness/numeric_extremes_test.cc
               LIBS opencv_imgcodecs)
add_dependencies(numeric_extremes_test hdr3d-render hdr3d-merge-cloud hdr3d-merge-image
                 hdr3d-estimate-response hdr3d-tonemap hdr3d-synth hdr3d-backproject)
