# ctest's package test (cmake -P): installs the build tree BIN into BIN/package-test/prefix,
# configures tests/package/consumer against it, builds it and runs it on GOLDEN's default case.
# Arguments: -DBIN=<build dir> -DSRC=<source dir> -DGOLDEN=<golden dir> -DGENERATOR=<generator>
set(root ${BIN}/package-test)
file(REMOVE_RECURSE ${root})
foreach(step
    "${CMAKE_COMMAND};--install;${BIN};--prefix;${root}/prefix"
    "${CMAKE_COMMAND};-S;${SRC}/tests/package/consumer;-B;${root}/build;-G;${GENERATOR};-DCMAKE_BUILD_TYPE=Release;-DCMAKE_PREFIX_PATH=${root}/prefix"
    "${CMAKE_COMMAND};--build;${root}/build"
    "${root}/build/consumer;${GOLDEN}/default.weights.safetensors;${GOLDEN}/default.io.safetensors")
  execute_process(COMMAND ${step} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message("${out}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "package test step failed (${rc}): ${step}\n${err}")
  endif()
endforeach()
