# Turns a text file into a C++ source defining one std::string_view, at build
# time (cmake -P, no external tool):
#   cmake -DINPUT=file.js -DOUTPUT=file.cc -DNAME=kSymbol -P EmbedText.cmake
# The symbol is swarmcap::view::embedded::NAME (declared in
# src/swarmcap/view/embedded.h). The text goes into a raw string literal; the
# build fails if the file contains the literal's delimiter or a NUL byte.
foreach(_v INPUT OUTPUT NAME)
  if(NOT DEFINED ${_v})
    message(FATAL_ERROR "EmbedText.cmake: -D${_v}=... is required")
  endif()
endforeach()
file(READ "${INPUT}" _text)
set(_delim "swarmcap_embed")
string(FIND "${_text}" ")${_delim}\"" _found)
if(NOT _found EQUAL -1)
  message(FATAL_ERROR "EmbedText.cmake: ${INPUT} contains the delimiter )${_delim}\"")
endif()
file(SIZE "${INPUT}" _bytes)
string(LENGTH "${_text}" _chars)
if(NOT _chars EQUAL _bytes)
  message(FATAL_ERROR "EmbedText.cmake: ${INPUT} has ${_bytes} bytes but reads as ${_chars} characters (a NUL byte?)")
endif()
file(WRITE "${OUTPUT}.tmp"
  "// Generated at build time from ${INPUT} by cmake/EmbedText.cmake. Do not edit.\n"
  "#include \"swarmcap/view/embedded.h\"\n\n"
  "namespace swarmcap::view::embedded {\n"
  "namespace {\n"
  "constexpr char kText[] = R\"${_delim}(${_text})${_delim}\";\n"
  "}  // namespace\n"
  "const std::string_view ${NAME}(kText, sizeof(kText) - 1);\n"
  "}  // namespace swarmcap::view::embedded\n")
file(COPY_FILE "${OUTPUT}.tmp" "${OUTPUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUTPUT}.tmp")
