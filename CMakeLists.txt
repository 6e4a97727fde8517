cmake_minimum_required(VERSION 3.25)
project(swarmcap VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(SWARMCAP_TOP_LEVEL OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(SWARMCAP_TOP_LEVEL ON)
endif()

option(SWARMCAP_BUILD_TESTS "Build the unit tests" ${SWARMCAP_TOP_LEVEL})
option(SWARMCAP_BUILD_BENCH "Build the Google Benchmark binaries" ${SWARMCAP_TOP_LEVEL})
option(SWARMCAP_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(SWARMCAP_WERROR "Treat warnings as errors" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(OpenMP REQUIRED)

include(cmake/SwarmcapHelpers.cmake)

if(SWARMCAP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

add_subdirectory(src/swarmcap)

if(SWARMCAP_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(SWARMCAP_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
