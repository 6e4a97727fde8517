# Google Benchmarks: every bench/*.cc goes into one executable,
# bin/swarmcap_bench (run it with --benchmark_filter=REGEX). Not tests: run by
# hand on an idle machine, see docs/LIKELIHOOD.md for the numbers.
file(GLOB _bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(_bench_srcs)
  add_executable(swarmcap_bench ${_bench_srcs})
  target_link_libraries(swarmcap_bench PRIVATE swarmcap::swarmcap benchmark::benchmark_main
                        swarmcap_options)
  target_include_directories(swarmcap_bench PRIVATE ${PROJECT_SOURCE_DIR})
  set_target_properties(swarmcap_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endif()
