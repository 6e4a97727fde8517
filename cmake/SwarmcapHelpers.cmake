# Helpers that make the build graph follow the module layering:
# a module links only the modules below it (listed in DEPS).

# -Wno-restrict: GCC 12 reports false positives inside libstdc++ string code (GCC bug 105329).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set(SWARMCAP_WARNING_FLAGS -Wall -Wextra -Wpedantic -Wshadow=local -Wnon-virtual-dtor -Wno-restrict)
else()  # clang (the fuzz build) has neither -Wshadow=local nor -Wno-restrict
  set(SWARMCAP_WARNING_FLAGS -Wall -Wextra -Wpedantic -Wnon-virtual-dtor)
endif()
if(SWARMCAP_WERROR)
  list(APPEND SWARMCAP_WARNING_FLAGS -Werror)
endif()

# Warnings and sanitizers for swarmcap's own sources only: every target links
# it PRIVATE, so a consumer of the installed package never inherits them.
add_library(swarmcap_options INTERFACE)
install(TARGETS swarmcap_options EXPORT swarmcapTargets)
target_compile_options(swarmcap_options INTERFACE $<BUILD_INTERFACE:${SWARMCAP_WARNING_FLAGS}>)
target_compile_features(swarmcap_options INTERFACE cxx_std_20)
if(SWARMCAP_SANITIZE)
  target_compile_options(swarmcap_options INTERFACE
    $<BUILD_INTERFACE:-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined>)
  target_link_options(swarmcap_options INTERFACE $<BUILD_INTERFACE:-fsanitize=address,undefined>)
  # Eigen assumes malloc unaligned under ASan (__SANITIZE_ADDRESS__) and then
  # keeps its own offset in front of every block, while the libraries we link
  # (pagmo, Ceres) and an uninstrumented consumer were built with glibc's
  # 16-byte-aligned malloc: an Eigen vector allocated on one side and freed on
  # the other is a heap-buffer-overflow or a bad free (pagmo::cmaes's members,
  # the package consumer). glibc and the ASan allocator both return 16-byte
  # aligned blocks on x86-64 (Eigen asserts it in this build), so say so.
  target_compile_definitions(swarmcap_options INTERFACE $<BUILD_INTERFACE:EIGEN_MALLOC_ALREADY_ALIGNED=1>)
endif()

# swarmcap_add_library(NAME SRCS a.cc b.cc DEPS other_module ... LIBS external ...)
function(swarmcap_add_library name)
  cmake_parse_arguments(ARG "" "" "SRCS;DEPS;LIBS" ${ARGN})
  add_library(swarmcap_${name} ${ARG_SRCS})
  add_library(swarmcap::${name} ALIAS swarmcap_${name})
  # Installed as swarmcap::<name> too (swarmcapConfig.cmake), headers under include/.
  set_target_properties(swarmcap_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(swarmcap_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  set(deps)
  foreach(dep ${ARG_DEPS})
    list(APPEND deps swarmcap_${dep})
  endforeach()
  target_link_libraries(swarmcap_${name} PUBLIC ${deps} ${ARG_LIBS} PRIVATE swarmcap_options)
  set_property(GLOBAL APPEND PROPERTY SWARMCAP_MODULES swarmcap_${name})
  swarmcap_install_module(${name})
endfunction()

# Installs a module's library and its public headers: every header of the
# module's folder but the private ones (*_internal.h, test helpers).
function(swarmcap_install_module name)
  install(TARGETS swarmcap_${name} EXPORT swarmcapTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  file(RELATIVE_PATH _rel ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  file(GLOB _headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
  list(FILTER _headers EXCLUDE REGEX "(_internal|_test_util|test_objectives)\\.h$")
  install(FILES ${_headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/${_rel})
endfunction()

# swarmcap_add_test(NAME SRCS a_test.cc DEPS module ...)
# Tests run with the repository root as working directory so that
# tests/data/... and ../shared/... resolve the same way everywhere.
function(swarmcap_add_test name)
  if(NOT SWARMCAP_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SRCS;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SRCS})
  set(deps)
  foreach(dep ${ARG_DEPS})
    list(APPEND deps swarmcap_${dep})
  endforeach()
  target_link_libraries(${name} PRIVATE ${deps} GTest::gtest GTest::gtest_main swarmcap_options)
  target_compile_definitions(${name} PRIVATE SWARMCAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)
endfunction()

# swarmcap_module(NAME DEPS other_module ... LIBS external ...)
# Every *.cc in the module's folder is a library source, except *_test.cc:
# each of those is a test executable NAME_<file> linked to the module.
function(swarmcap_module name)
  cmake_parse_arguments(ARG "" "" "DEPS;LIBS;TEST_LIBS" ${ARGN})
  file(GLOB _all CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
  set(_srcs)
  set(_tests)
  foreach(f ${_all})
    if(f MATCHES "_test\\.cc$")
      list(APPEND _tests ${f})
    else()
      list(APPEND _srcs ${f})
    endif()
  endforeach()
  if(NOT _srcs)
    message(STATUS "swarmcap: module ${name} has no sources yet; skipped")
    return()
  endif()
  swarmcap_add_library(${name} SRCS ${_srcs} DEPS ${ARG_DEPS} LIBS ${ARG_LIBS})
  foreach(t ${_tests})
    get_filename_component(_stem ${t} NAME_WE)
    swarmcap_add_test(${name}_${_stem} SRCS ${t} DEPS ${name})
    if(TARGET ${name}_${_stem} AND ARG_TEST_LIBS)
      target_link_libraries(${name}_${_stem} PRIVATE ${ARG_TEST_LIBS})
    endif()
  endforeach()
endfunction()
