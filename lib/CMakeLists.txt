# cwm_core: geometry, network blocks, the world model, losses, I/O. Header templates plus the
# non-template parts (file formats, configuration). Every .cpp below lib/ except the CLI's and the
# Python module's (lib/python/, built by the top-level CMakeLists.txt).
file(GLOB_RECURSE CWM_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER CWM_CORE_SOURCES EXCLUDE REGEX ".*/lib/(cli|python)/.*")
add_library(cwm_core STATIC ${CWM_CORE_SOURCES})
target_include_directories(cwm_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                           $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}> ${RANDOM123_INCLUDE_DIR})
target_link_libraries(cwm_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Ceres::ceres
                                      Threads::Threads)
# Random123 headers trip -Wpedantic; they are a system dependency.
target_compile_definitions(cwm_core PUBLIC EIGEN_DONT_PARALLELIZE)
# The shipped model's path (io/shipped_model.cpp) is inside the source tree.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/io/shipped_model.cpp PROPERTIES
                            COMPILE_DEFINITIONS CWM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# The command-line oracle `cwm`.
file(GLOB_RECURSE CWM_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(cwm ${CWM_CLI_SOURCES})
target_link_libraries(cwm PRIVATE cwm_core cwm_integrators CLI11::CLI11)
target_compile_definitions(cwm PRIVATE CWM_SOURCE_DIR="${CMAKE_SOURCE_DIR}" CWM_VERSION="${PROJECT_VERSION}")
