# Writes OUTPUT, a C++ source defining `extern const char <symbol>[]` in namespace NAMESPACE for
# every symbol=file of FILES (a list), each file's text verbatim in a raw string literal, so that
# the binaries carry the experimental series shipped in studies/data/ and run anywhere.
set(text "// Generated from the files named below by studies/embed_text.cmake; do not edit.\nnamespace ${NAMESPACE} {\n")
foreach(entry IN LISTS FILES)
  string(REPLACE "=" ";" parts "${entry}")
  list(GET parts 0 symbol)
  list(GET parts 1 file)
  file(READ "${file}" content)
  string(FIND "${content}" ")sph_text\"" bad)
  if(NOT bad EQUAL -1)
    message(FATAL_ERROR "${file} contains the raw-string delimiter )sph_text\"")
  endif()
  get_filename_component(name "${file}" NAME)
  string(APPEND text "// ${name}\nextern const char ${symbol}[] = R\"sph_text(${content})sph_text\";\n")
endforeach()
string(APPEND text "}  // namespace ${NAMESPACE}\n")
file(WRITE "${OUTPUT}.tmp" "${text}")
file(RENAME "${OUTPUT}.tmp" "${OUTPUT}")
