# cwm_integrators: schemes, sub-steps, force fields, reference solvers (SUNDIALS, Boost.Odeint).
file(GLOB_RECURSE CWM_INTEGRATOR_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(cwm_integrators STATIC ${CWM_INTEGRATOR_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/empty.cpp)
target_include_directories(cwm_integrators PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/..>)
target_link_libraries(cwm_integrators PUBLIC cwm_core SUNDIALS::cvode_shared SUNDIALS::arkode_shared
                                             SUNDIALS::nvecserial_shared)
# cwm_core's trainer and tapes name the sub-step variants (substeps/variant_names.cpp, here): the
# two static libraries depend on each other, and CMake repeats such a cycle on every link line.
# INTERFACE: only what links cwm_core needs this library; cwm_core itself compiles as before.
target_link_libraries(cwm_core INTERFACE cwm_integrators)
