# The Python module: build/python/swarmcap.<abi>.so, imported with
#   PYTHONPATH=build/python /usr/bin/python3 -c "import swarmcap"
# Built with Debian's pybind11 against Debian's Python (scripts run with
# /usr/bin/python3, which has python3-numpy and python3-pytest).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 2.6 CONFIG REQUIRED)
pybind11_add_module(swarmcap_python swarmcap_module.cc)
set_target_properties(swarmcap_python PROPERTIES OUTPUT_NAME swarmcap
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(swarmcap_python PRIVATE swarmcap::swarmcap swarmcap_options)

if(SWARMCAP_BUILD_TESTS AND TARGET swarmcap)
  add_test(NAME python_tests
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_tests PROPERTIES
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SWARMCAP_BINARY=$<TARGET_FILE:swarmcap>"
    TIMEOUT 600)
  # A sanitized module (scripts/test.sh --sanitize) needs the ASan runtime loaded first into the
  # uninstrumented interpreter; Python's own allocations are not ours to leak-check. libstdc++ is
  # preloaded too: Python does not link it, so at ASan's start its __cxa_throw interceptor finds no
  # real __cxa_throw and the module's first exception (an InputError) aborts the interpreter.
  if(SWARMCAP_SANITIZE)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                    OUTPUT_VARIABLE _swarmcap_libasan OUTPUT_STRIP_TRAILING_WHITESPACE)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so
                    OUTPUT_VARIABLE _swarmcap_libstdcxx OUTPUT_STRIP_TRAILING_WHITESPACE)
    set_property(TEST python_tests APPEND PROPERTY ENVIRONMENT
                 "LD_PRELOAD=${_swarmcap_libasan}:${_swarmcap_libstdcxx};ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
  endif()
endif()
