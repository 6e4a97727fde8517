# Integration tests: the command-line tool run as a user runs it.
if(SWARMCAP_BUILD_TESTS AND TARGET swarmcap)
  add_executable(cli_test cli_test.cc)
  target_link_libraries(cli_test PRIVATE GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json swarmcap_options)
  target_compile_definitions(cli_test PRIVATE SWARMCAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                              SWARMCAP_BINARY="$<TARGET_FILE:swarmcap>")
  target_include_directories(cli_test PRIVATE ${PROJECT_SOURCE_DIR})
  add_dependencies(cli_test swarmcap)
  gtest_discover_tests(cli_test WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)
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
