# swarmcap_add_cli_test(NAME LIBS ...): a test of the command-line tool run as
# a user runs it (tests/cli_testing.h), linked to LIBS to read what it writes.
function(swarmcap_add_cli_test name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json
                                        swarmcap_options)
  target_compile_definitions(${name} PRIVATE SWARMCAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             SWARMCAP_BINARY="$<TARGET_FILE:swarmcap>")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  add_dependencies(${name} swarmcap)
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)
endfunction()

if(SWARMCAP_BUILD_TESTS AND TARGET swarmcap)
  # Exit codes, messages, JSON output, the output-folder rule.
  swarmcap_add_cli_test(cli_test)
  # info on C3D files and the export verb; reads what they write with the library.
  swarmcap_add_cli_test(c3d_cli_test LIBS swarmcap::swarmcap)
  # swarmcap subject: calibration from a C3D, VSK import, errors and the output rule.
  swarmcap_add_cli_test(subject_cli_test LIBS swarmcap::swarmcap)
  # swarmcap synth --markers: a take from a C3D recording, its errors, track's refusal, info.
  swarmcap_add_cli_test(marker_synth_cli_test LIBS swarmcap::swarmcap)
  # swarmcap label: 3-D point labelling of a C3D or points.csv, outputs, errors and the output rule.
  swarmcap_add_cli_test(label_cli_test LIBS swarmcap::swarmcap)
  # fit/track --subject: a calibrated subject's floor and tracking on a take of its markers, labels.csv, errors.
  swarmcap_add_cli_test(subject_track_cli_test LIBS swarmcap::swarmcap)
  # Strict BVH grammar of everything swarmcap writes, and the 6-channel rule.
  swarmcap_add_cli_test(bvh_export_test LIBS swarmcap_synth swarmcap_io)
  # Workflows: track --frames, the pose parameters' names, info's format names, batch.
  swarmcap_add_cli_test(workflow_cli_test)

  # Every kind of motion.bvh imported in headless Blender 3.4, joints vs markers.csv within 0.02 mm
  # (scripts/blender_bvh_check.sh); skipped (exit 3, with its message) without Blender.
  add_test(NAME blender_bvh_check
           COMMAND ${CMAKE_COMMAND} -E env "SWARMCAP_BLENDER_CLIPS=cmu_s02_walk_t01.bvh cmu_s02_walk_t01.amc"
                   bash ${PROJECT_SOURCE_DIR}/scripts/blender_bvh_check.sh $<TARGET_FILE:swarmcap>
                   ${PROJECT_BINARY_DIR}/blender_bvh_check)
  set_tests_properties(blender_bvh_check PROPERTIES SKIP_RETURN_CODE 3 TIMEOUT 900)

  # swarmcap live: 1,000 frames streamed at 120 Hz over TCP (and 100 over stdin), every pose back, in
  # order, equal to track's (scripts/live_stream.py).
  add_test(NAME live_stream_test
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/live_stream_test.sh $<TARGET_FILE:swarmcap>
                   ${PROJECT_BINARY_DIR}/live_stream_test)
  set_tests_properties(live_stream_test PROPERTIES TIMEOUT 600)

  # The installed CMake package: install, build examples/consumer/ against it, run it.
  add_test(NAME package_consumer
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/package_consumer_test.sh ${PROJECT_BINARY_DIR}
                   $<TARGET_FILE:swarmcap> ${CMAKE_GENERATOR})
  set_tests_properties(package_consumer PROPERTIES TIMEOUT 300)
  if(SWARMCAP_SANITIZE)  # the installed libraries are instrumented: the consumer links the runtimes
    set_property(TEST package_consumer APPEND PROPERTY ENVIRONMENT
                 "SWARMCAP_CONSUMER_LDFLAGS=-fsanitize=address,undefined")
  endif()
endif()

# Inputs the fuzzers found (tests/data/fuzz/<reader>/), replayed through
# the readers with the normal compiler (fuzz/fuzz_targets.h).
if(SWARMCAP_BUILD_TESTS)
  add_executable(fuzz_regression_test fuzz_regression_test.cc)
  target_link_libraries(fuzz_regression_test PRIVATE swarmcap_io swarmcap_camera GTest::gtest GTest::gtest_main
                                                     swarmcap_options)
  target_compile_definitions(fuzz_regression_test PRIVATE SWARMCAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(fuzz_regression_test PRIVATE ${PROJECT_SOURCE_DIR})
  gtest_discover_tests(fuzz_regression_test WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)
endif()

# `swarmcap view` in headless Chromium (tests/viewer/): two frames rendered,
# not blank, different. Skipped (exit 77) without Chromium or Python's PIL
# unless SWARMCAP_REQUIRE_BROWSER=1 (scripts/test.sh with SWARMCAP_WITH_VIEWER=1).
if(SWARMCAP_BUILD_TESTS AND TARGET swarmcap AND SWARMCAP_WITH_VIEWER)
  add_test(NAME view_browser_test
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/viewer/view_browser_test.sh $<TARGET_FILE:swarmcap>
                   ${CMAKE_CURRENT_BINARY_DIR}/view_browser_test)
  set_tests_properties(view_browser_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
