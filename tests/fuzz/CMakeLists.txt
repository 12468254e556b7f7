# libFuzzer targets of the parsers, one per input format (fuzz_entries.hpp holds the entry
# functions; the ordinary suite's fuzz_regressions_test.cpp feeds tests/fuzz/regressions/<target>/
# to the same functions). Configured only with -DCWM_FUZZ=ON in a clang build dir of its own
# (scripts/fuzz.sh); the top-level CMakeLists.txt then stops after the libraries.
set(CWM_FUZZ_TARGETS safetensors model_config loss_config scheme field_spec model_inputs)

# The model layer's translation units the parsers call, and only those: the targets are built
# cold on every CI run (scripts/test.sh), and with the whole of cwm_model (training, tapes, the
# oracle check) that build had 52 steps instead of 26 (145 s cold on 2 cores, README). The core and integrator layers are small and linked
# whole. A new call from a parser into another file of lib/ shows up as an undefined symbol at
# the link of the fuzz targets; add that file here.
set(CWM_FUZZ_MODEL_SOURCES model/config.cpp model/model_io.cpp model/rollout_io.cpp
                           losses/loss_config.cpp losses/loss_io.cpp losses/diffusion.cpp losses/phase2.cpp
                           grad/gradients.cpp)
list(TRANSFORM CWM_FUZZ_MODEL_SOURCES PREPEND ${CMAKE_SOURCE_DIR}/lib/)
add_library(cwm_fuzz_parsers STATIC ${CWM_FUZZ_MODEL_SOURCES})
target_link_libraries(cwm_fuzz_parsers PUBLIC cwm_integrators)

# One libFuzzer main for all targets (it picks the entry by the executable's name).
add_library(cwm_fuzz_main OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_target.cpp)
target_link_libraries(cwm_fuzz_main PUBLIC cwm_fuzz_parsers)
target_include_directories(cwm_fuzz_main PRIVATE ${CMAKE_SOURCE_DIR}/tests)
foreach(t ${CWM_FUZZ_TARGETS})
  add_executable(fuzz_${t} $<TARGET_OBJECTS:cwm_fuzz_main>)
  target_link_libraries(fuzz_${t} PRIVATE cwm_fuzz_parsers)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
add_custom_target(fuzz_all)
list(TRANSFORM CWM_FUZZ_TARGETS PREPEND fuzz_ OUTPUT_VARIABLE CWM_FUZZ_EXECUTABLES)
add_dependencies(fuzz_all ${CWM_FUZZ_EXECUTABLES})
