# The likelihood module sits between io and track in the layering; until
# src/swarmcap/CMakeLists.txt lists it, add it from here.
if(NOT TARGET swarmcap_likelihood AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/../likelihood/CMakeLists.txt)
  add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../likelihood ${CMAKE_CURRENT_BINARY_DIR}/../likelihood)
endif()
swarmcap_module(track DEPS eval synth likelihood optim io body camera geometry util LIBS nlohmann_json::nlohmann_json)
