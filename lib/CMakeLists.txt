# The layers below lib/ (cmake/layers.txt is the one table of layers and folders; the layering
# test, ctest `layers`, keeps the includes running down it):
#   cwm_core   scalar types, geometry, safetensors/JSON I/O, the Philox module (lib/core,
#              lib/random, lib/geometry, lib/io); header-only dependencies but for Threads.
#   cwm_model  network blocks, the world model and the model as a field, loss terms, tapes and
#              gradients, losses, data, training, the oracle check (lib/nn ... lib/check).
# The integrators' layers (cwm_integrators, cwm_reference, cwm_fits) are in integrators/.
cwm_layer_sources(core CWM_CORE_SOURCES)
# lib/distributed has one communicator per build: MPI_COMM_WORLD's, or the single rank's.
if(CWM_MPI)
  list(FILTER CWM_CORE_SOURCES EXCLUDE REGEX "/distributed/communicator_single\\.cpp$")
else()
  list(FILTER CWM_CORE_SOURCES EXCLUDE REGEX "/distributed/communicator_mpi\\.cpp$")
endif()
add_library(cwm_core STATIC ${CWM_CORE_SOURCES})
target_include_directories(cwm_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                           $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}> ${RANDOM123_INCLUDE_DIR})
target_link_libraries(cwm_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads)
# Random123 headers trip -Wpedantic; they are a system dependency.
target_compile_definitions(cwm_core PUBLIC EIGEN_DONT_PARALLELIZE)
if(CWM_MPI)
  target_link_libraries(cwm_core PUBLIC MPI::MPI_CXX)
  target_compile_definitions(cwm_core PUBLIC CWM_WITH_MPI=1)
endif()
# The shipped model's path (io/shipped_model.cpp) is inside the source tree.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/io/shipped_model.cpp PROPERTIES
                            COMPILE_DEFINITIONS CWM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

cwm_layer_sources(model CWM_MODEL_SOURCES)
add_library(cwm_model STATIC ${CWM_MODEL_SOURCES})
target_link_libraries(cwm_model PUBLIC cwm_integrators)

# cwm_runs: whole runs of a scheme on a field spec, the world model's included (lib/runs: what
# `cwm simulate` and cwm.simulate in Python share). Above the model layer because a field spec
# may name the world model; below the reference layer, whose runs (integrators/reference/
# reference_run.*, `cwm reference` and cwm.reference) build their fields the same way.
cwm_layer_sources(runs CWM_RUNS_SOURCES)
add_library(cwm_runs STATIC ${CWM_RUNS_SOURCES})
target_link_libraries(cwm_runs PUBLIC cwm_model)

# Every library layer, for what may use all of them (tests, studies, the Python module).
add_library(cwm_all_layers INTERFACE)
# cwm_model first: the link line then meets the project's own (x86-64-v3) instantiations of Eigen
# templates, e.g. lib/data/teacher.cpp's JacobiSVD<Mat<double>>, before the SSE2-built ones inside
# the static libceres.a that cwm_fits brings; the first definition seen wins, and with Ceres' first
# teacher_test, eval_log_test and the other training tests crashed in JacobiSVD (mixed 16/32-byte
# alignment; integrators/fits/identification.cpp says which Ceres path the same clash rules out).
target_link_libraries(cwm_all_layers INTERFACE cwm_model cwm_runs cwm_reference cwm_fits)

# The command-line oracle is two executables with one command line. `cwm-full` has every
# subcommand. `cwm` has those that need neither Ceres nor SUNDIALS (rollout, loss, check, info,
# train, simulate, ...) and so links only core, integrators and model: the dynamic loader maps
# no solver libraries (about 12 ms of a 22 ms rollout before). For anything else (a solver
# command, --help, no subcommand, a typo) it execs `cwm-full` beside it with the same arguments,
# so help, messages and exit codes are the full command line's (cli/dispatch.cpp).
set(CWM_SOLVER_COMMANDS cmd_fit_hodge.cpp cmd_identify.cpp cmd_reference.cpp cmd_compare.cpp)
file(GLOB CWM_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
set(CWM_CLI_LIGHT_SOURCES ${CWM_CLI_SOURCES})
foreach(cmd ${CWM_SOLVER_COMMANDS})
  list(FILTER CWM_CLI_LIGHT_SOURCES EXCLUDE REGEX "/cli/${cmd}$")
endforeach()
add_executable(cwm-full ${CWM_CLI_SOURCES})
target_link_libraries(cwm-full PRIVATE cwm_all_layers CLI11::CLI11)
add_executable(cwm ${CWM_CLI_LIGHT_SOURCES})
target_link_libraries(cwm PRIVATE cwm_runs CLI11::CLI11)
target_link_options(cwm PRIVATE LINKER:--as-needed)
# Static (Debian ships libc.a, libm.a and libstdc++.a): the dynamic loader then maps and relocates
# nothing at exec. Not with the sanitizers, whose runtimes are shared libraries, nor with MPI,
# which Debian ships as shared libraries only.
if(NOT CWM_SANITIZE AND NOT CWM_MPI)
  target_link_options(cwm PRIVATE -static)
endif()
target_compile_definitions(cwm PRIVATE CWM_FULL_EXECUTABLE="cwm-full")
add_dependencies(cwm cwm-full)  # building `cwm` builds what it execs
foreach(exe cwm cwm-full)
  target_compile_definitions(${exe} PRIVATE CWM_SOURCE_DIR="${CMAKE_SOURCE_DIR}" CWM_VERSION="${PROJECT_VERSION}")
endforeach()
