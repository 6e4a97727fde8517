# The data and the page of `swarmcap view` (a self-contained three.js page).
# The page's template and script (viewer/page.html, viewer/app.js) are always
# compiled in; three.js (viewer/node_modules/three, `npm ci` in viewer/) only
# with -DSWARMCAP_WITH_VIEWER=ON, as the library swarmcap_view_three, whose
# public definition tells the command line that `view` is available.
swarmcap_module(view DEPS io body camera util LIBS nlohmann_json::nlohmann_json fmt::fmt
                TEST_LIBS swarmcap_synth)

# swarmcap_embed_text(TARGET INPUT NAME): compiles INPUT into TARGET as the
# std::string_view swarmcap::view::embedded::NAME (see embedded.h).
function(swarmcap_embed_text target input name)
  set(_out ${CMAKE_CURRENT_BINARY_DIR}/embedded_${name}.cc)
  add_custom_command(
    OUTPUT ${_out}
    COMMAND ${CMAKE_COMMAND} -DINPUT=${input} -DOUTPUT=${_out} -DNAME=${name}
            -P ${PROJECT_SOURCE_DIR}/cmake/EmbedText.cmake
    DEPENDS ${input} ${PROJECT_SOURCE_DIR}/cmake/EmbedText.cmake
    COMMENT "Embedding ${input}"
    VERBATIM)
  target_sources(${target} PRIVATE ${_out})
endfunction()

set(_viewer ${PROJECT_SOURCE_DIR}/viewer)
swarmcap_embed_text(swarmcap_view ${_viewer}/page.html kPageHtml)
swarmcap_embed_text(swarmcap_view ${_viewer}/app.js kAppJs)

if(SWARMCAP_WITH_VIEWER)
  set(_three ${_viewer}/node_modules/three)
  foreach(_f build/three.core.js build/three.module.js examples/jsm/controls/OrbitControls.js package.json)
    if(NOT EXISTS ${_three}/${_f})
      message(FATAL_ERROR "SWARMCAP_WITH_VIEWER=ON but ${_three}/${_f} is missing: run `npm ci` in viewer/ "
                          "(SWARMCAP_WITH_VIEWER=1 bash scripts/setup.sh does it)")
    endif()
  endforeach()
  # The version, from the package that is embedded.
  file(READ ${_three}/package.json _three_package)
  string(JSON _three_version GET "${_three_package}" version)
  set(_version_txt ${CMAKE_CURRENT_BINARY_DIR}/three_version.txt)
  file(CONFIGURE OUTPUT ${_version_txt} CONTENT "${_three_version}")
  add_library(swarmcap_view_three STATIC)
  target_link_libraries(swarmcap_view_three PUBLIC swarmcap_view PRIVATE swarmcap_options)
  swarmcap_embed_text(swarmcap_view_three ${_three}/build/three.core.js kThreeCoreJs)
  swarmcap_embed_text(swarmcap_view_three ${_three}/build/three.module.js kThreeModuleJs)
  swarmcap_embed_text(swarmcap_view_three ${_three}/examples/jsm/controls/OrbitControls.js kOrbitControlsJs)
  swarmcap_embed_text(swarmcap_view_three ${_version_txt} kThreeVersion)
  target_compile_definitions(swarmcap_view_three PUBLIC SWARMCAP_WITH_VIEWER=1)
  message(STATUS "swarmcap: viewer on, three.js ${_three_version} embedded")
endif()
