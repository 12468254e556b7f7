# The Python module `cwm` (module.cpp), built into <build>/python so that
# `PYTHONPATH=<build>/python python3 -c "import cwm"` works from the build tree, and installed
# into <prefix>/lib/python3/dist-packages by `cmake --install`. It links the same static
# libraries as the CLI, which must then be position-independent.
# The interpreter is chosen in the top-level CMakeLists.txt (Debian's /usr/bin/python3).
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)

set_target_properties(cwm_core cwm_integrators cwm_model cwm_runs cwm_reference cwm_fits PROPERTIES POSITION_INDEPENDENT_CODE ON)
# NO_EXTRAS: no link-time optimisation (the static libraries are not LTO objects) and no strip.
pybind11_add_module(cwm_python NO_EXTRAS module.cpp numpy_tensors.cpp simulation_bindings.cpp)
set_target_properties(cwm_python PROPERTIES OUTPUT_NAME cwm LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_include_directories(cwm_python PRIVATE ${CMAKE_SOURCE_DIR}/lib)
target_link_libraries(cwm_python PRIVATE cwm_all_layers)
target_compile_definitions(cwm_python PRIVATE CWM_VERSION="${PROJECT_VERSION}")
install(TARGETS cwm_python LIBRARY DESTINATION lib/python3/dist-packages)

# The module's tests (tests/python, pytest) against the golden vectors, as one ctest test.
add_test(NAME python_module
         COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_SOURCE_DIR}/tests/python)
set_tests_properties(python_module PROPERTIES TIMEOUT 600 ENVIRONMENT
  "PYTHONPATH=${CMAKE_BINARY_DIR}/python;CWM_GOLDEN_DIR=${CWM_GOLDEN_DIR};CWM_SOURCE_DIR=${CMAKE_SOURCE_DIR};CWM_BINARY_DIR=${CMAKE_BINARY_DIR}")
if(CWM_SANITIZE)
  # An ASan-instrumented extension module needs the ASan runtime loaded before anything else, and
  # the interpreter is not instrumented: preload libasan. CPython frees none of its own objects at
  # exit, so leak detection is off for this one test (ASan errors and UBSan still stop it). The
  # option is appended to the caller's ASAN_OPTIONS (a later option wins), so the other checks
  # scripts/sanitize.sh asks for stay on here too.
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE cwm_libasan
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  set_property(TEST python_module APPEND PROPERTY ENVIRONMENT "LD_PRELOAD=${cwm_libasan}")
  set_property(TEST python_module PROPERTY ENVIRONMENT_MODIFICATION "ASAN_OPTIONS=string_append::detect_leaks=0")
endif()
