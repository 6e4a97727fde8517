# libFuzzer harnesses, one per reader (fuzz_targets.h): swarmcap_fuzz_<name>.
# Configure a separate build with clang and -DSWARMCAP_FUZZ=ON; every module
# is then compiled with -fsanitize=fuzzer-no-link,address,undefined (see the
# top-level CMakeLists.txt). scripts/fuzz.sh does all of it.
set(SWARMCAP_FUZZ_TARGETS bvh asf amc take_json cameras_json detections_csv truth_csv opencv_yaml toml qca c3d)
foreach(_t ${SWARMCAP_FUZZ_TARGETS})
  add_executable(swarmcap_fuzz_${_t} fuzz_main.cc)
  target_compile_definitions(swarmcap_fuzz_${_t} PRIVATE SWARMCAP_FUZZ_TARGET="${_t}")
  target_include_directories(swarmcap_fuzz_${_t} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(swarmcap_fuzz_${_t} PRIVATE swarmcap_io swarmcap_camera swarmcap_options)
  target_link_options(swarmcap_fuzz_${_t} PRIVATE -fsanitize=fuzzer)
endforeach()
add_custom_target(swarmcap_fuzz)
foreach(_t ${SWARMCAP_FUZZ_TARGETS})
  add_dependencies(swarmcap_fuzz swarmcap_fuzz_${_t})
endforeach()
