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
                 hdr3d-backproject hdr3d-merge-cloud hdr3d-render hdr3d-colourmap hdr3d-groups hdr3d-rig hdr3d-import
                 hdr3d-odometry)

# The output layer and input files (issue 27): special files written through, "-", mode and
# owner kept, long names, every terminating signal, checks before work, failing runs change
# nothing, hidden and non-regular inputs, standard output errors, a private mount namespace.
hdr3d_add_test(output_layer_test SOURCES robustness/output_layer_test.cc)
add_dependencies(output_layer_test hdr3d-convert-cloud hdr3d-info hdr3d-tonemap hdr3d-render
                 hdr3d-synth hdr3d-merge-cloud hdr3d-convert-depth)
# Messages, library noise, validation gaps and determinism (issue 27): one-line errors with
# quoted names, no OpenCV/TBB text, the pixel limit on TIFF, frame cameras, calibrate's bytes.
hdr3d_add_test(messages_test SOURCES robustness/messages_test.cc
               LIBS opencv_imgcodecs opencv_imgproc opencv_calib3d OpenEXR::OpenEXR)
add_dependencies(messages_test hdr3d-info hdr3d-synth hdr3d-tonemap hdr3d-render
                 hdr3d-convert-depth hdr3d-merge-image hdr3d-backproject hdr3d-estimate-response
                 hdr3d-merge-cloud hdr3d-calibrate)
# Arithmetic on extreme finite input (certainty and light near 3.4e38, exposures 1e+-300, stray
# truth pixels, uniform and one-pixel images): the library stages and the tools (issue 27).
hdr3d_add_test(numeric_extremes_test SOURCES robustness/numeric_extremes_test.cc
               LIBS opencv_imgcodecs)
add_dependencies(numeric_extremes_test hdr3d-render hdr3d-merge-cloud hdr3d-merge-image
                 hdr3d-estimate-response hdr3d-tonemap hdr3d-synth hdr3d-backproject)
