# `cmake --install build --prefix P` gives P/lib/cmake/swarmcap/swarmcapConfig.cmake:
#   find_package(swarmcap REQUIRED)
#   target_link_libraries(app PRIVATE swarmcap::swarmcap)
# swarmcap::swarmcap links every module (swarmcap::util ... swarmcap::experiment,
# swarmcap::viz in a build with OpenCV); headers are included as
# "swarmcap/<module>/<file>.h" (examples/consumer/ shows it).
include(CMakePackageConfigHelpers)
set(SWARMCAP_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/swarmcap)
install(EXPORT swarmcapTargets NAMESPACE swarmcap:: DESTINATION ${SWARMCAP_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/swarmcapConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/swarmcapConfig.cmake INSTALL_DESTINATION ${SWARMCAP_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/swarmcapConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/swarmcapConfig.cmake ${PROJECT_BINARY_DIR}/swarmcapConfigVersion.cmake
        DESTINATION ${SWARMCAP_CMAKE_DIR})
