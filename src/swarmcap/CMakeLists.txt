# Modules, lowest layer first: a module links only modules listed before it.
#   util -> geometry -> camera, body -> io -> optim -> synth -> likelihood -> smooth -> subject -> eval -> track -> experiment
#   -> view (the page of `swarmcap view`; three.js only with SWARMCAP_WITH_VIEWER) -> viz (optional, SWARMCAP_WITH_OPENCV) -> exe
foreach(_m util geometry camera body io optim synth likelihood smooth subject eval track experiment view)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_m}/CMakeLists.txt)
    add_subdirectory(${_m})
  endif()
endforeach()
if(SWARMCAP_WITH_OPENCV)
  add_subdirectory(viz)
endif()

# The umbrella target.
add_library(swarmcap_all INTERFACE)
get_property(_modules GLOBAL PROPERTY SWARMCAP_MODULES)
target_link_libraries(swarmcap_all INTERFACE ${_modules})
add_library(swarmcap::swarmcap ALIAS swarmcap_all)
set_target_properties(swarmcap_all PROPERTIES EXPORT_NAME swarmcap)
install(TARGETS swarmcap_all EXPORT swarmcapTargets)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/exe/CMakeLists.txt)
  add_subdirectory(exe)
endif()
