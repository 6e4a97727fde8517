file(GLOB _exe_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(FILTER _exe_srcs EXCLUDE REGEX "_test\\.cc$")
add_executable(swarmcap ${_exe_srcs})
target_link_libraries(swarmcap PRIVATE swarmcap::swarmcap CLI11::CLI11 fmt::fmt
                      nlohmann_json::nlohmann_json swarmcap_options)
if(TARGET swarmcap_view_three)
  target_link_libraries(swarmcap PRIVATE swarmcap_view_three)
endif()
set_target_properties(swarmcap PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
