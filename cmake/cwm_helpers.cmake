# cwm_add_test(NAME src... [LIBS lib...] [ENVIRONMENT_MODIFICATION entry]): a GoogleTest
# executable registered with ctest, each of its tests with the ctest ENVIRONMENT_MODIFICATION
# entry if given. Tests run from the build directory; CWM_GOLDEN_DIR and CWM_SOURCE_DIR are
# compiled in.
function(cwm_add_test name)
  cmake_parse_arguments(T "" "ENVIRONMENT_MODIFICATION" "LIBS" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE cwm_all_layers ${T_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    CWM_GOLDEN_DIR="${CWM_GOLDEN_DIR}" CWM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    CWM_BINARY_DIR="${CMAKE_BINARY_DIR}" CWM_VERSION="${PROJECT_VERSION}")
  include(GoogleTest)
  set(properties TIMEOUT 600)
  if(T_ENVIRONMENT_MODIFICATION)
    list(APPEND properties ENVIRONMENT_MODIFICATION "${T_ENVIRONMENT_MODIFICATION}")
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${properties})
endfunction()

# cwm_add_benchmark(NAME src... [LIBS lib...]): a Google Benchmark executable (not a test).
function(cwm_add_benchmark name)
  cmake_parse_arguments(T "" "" "LIBS" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE cwm_all_layers ${T_LIBS} benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE
    CWM_GOLDEN_DIR="${CWM_GOLDEN_DIR}" CWM_SOURCE_DIR="${CMAKE_SOURCE_DIR}" CWM_BINARY_DIR="${CMAKE_BINARY_DIR}")
endfunction()
