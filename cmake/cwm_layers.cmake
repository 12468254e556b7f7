# cwm_layer_sources(LAYER OUT): the .cpp files of layer LAYER's folders in cmake/layers.txt, the
# one table of the layers (scripts/check_layers.py, ctest `layers`, checks the includes against
# it). Each library layer is one static library cwm_<layer> built from these files.
function(cwm_layer_sources layer out)
  file(STRINGS ${CMAKE_SOURCE_DIR}/cmake/layers.txt rows REGEX "^${layer}[ \t]*\\|")
  list(LENGTH rows n)
  if(NOT n EQUAL 1)
    message(FATAL_ERROR "cmake/layers.txt: expected one row for layer '${layer}', found ${n}")
  endif()
  string(REGEX REPLACE "^[^|]*\\|([^|]*)\\|.*$" "\\1" folders "${rows}")
  separate_arguments(folders UNIX_COMMAND "${folders}")
  set(files "")
  foreach(folder ${folders})
    file(GLOB_RECURSE found CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/${folder}/*.cpp)
    list(APPEND files ${found})
  endforeach()
  set(${out} ${files} PARENT_SCOPE)
endfunction()
