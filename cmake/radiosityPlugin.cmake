# radiosity_add_plugin(NAME SOURCES...): a kernel plug-in, NAME.so, loaded with
# `radiosity --plugin NAME.so ...`. A MODULE library (never linked into a program) compiled
# against the kernels' headers; the rad:: symbols it uses are the program's.
function(radiosity_add_plugin name)
  add_library(${name} MODULE ${ARGN})
  target_link_libraries(${name} PRIVATE radiosity::plugin)
  set_target_properties(${name} PROPERTIES PREFIX "" CXX_EXTENSIONS OFF)
endfunction()
