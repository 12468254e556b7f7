# libFuzzer targets of the parsers, one per input format (fuzz_entries.hpp holds the entry
# functions; the ordinary suite's fuzz_regressions_test.cpp feeds tests/fuzz/regressions/<target>/
# to the same functions). Configured only with -DCWM_FUZZ=ON in a clang build dir of its own
# (scripts/fuzz.sh); the top-level CMakeLists.txt then stops after the libraries.
set(CWM_FUZZ_TARGETS safetensors model_config loss_config scheme field_spec model_inputs)
foreach(t ${CWM_FUZZ_TARGETS})
  add_executable(fuzz_${t} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_target.cpp)
  target_link_libraries(fuzz_${t} PRIVATE cwm_model)  # the parsers of every layer up to the model
  target_include_directories(fuzz_${t} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  # The one entry this executable fuzzes: cwm::fuzz::<target>(data, size).
  target_compile_definitions(fuzz_${t} PRIVATE CWM_FUZZ_ENTRY=${t})
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
add_custom_target(fuzz_all)
list(TRANSFORM CWM_FUZZ_TARGETS PREPEND fuzz_ OUTPUT_VARIABLE CWM_FUZZ_EXECUTABLES)
add_dependencies(fuzz_all ${CWM_FUZZ_EXECUTABLES})
