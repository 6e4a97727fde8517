file(GLOB _exe_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(FILTER _exe_srcs EXCLUDE REGEX "_test\\.cc$")
add_executable(swarmcap ${_exe_srcs})
target_link_libraries(swarmcap PRIVATE swarmcap::swarmcap CLI11::CLI11 fmt::fmt
                      nlohmann_json::nlohmann_json swarmcap_options)
set_target_properties(swarmcap PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
install(TARGETS swarmcap RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
