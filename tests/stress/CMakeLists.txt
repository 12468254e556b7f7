# The boundary stress program (boundary_stress.cpp). ctest runs a quick size (each preset with its
# default variants, on every stress model); scripts/stress.sh the full 10^5 rollouts over every
# variant combination.
add_executable(boundary_stress boundary_stress.cpp)
target_link_libraries(boundary_stress PRIVATE cwm_model CLI11::CLI11)
target_compile_definitions(boundary_stress PRIVATE CWM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_test(NAME boundary_stress_quick COMMAND boundary_stress --defaults-only --rollouts 600)
set_tests_properties(boundary_stress_quick PROPERTIES TIMEOUT 600)
