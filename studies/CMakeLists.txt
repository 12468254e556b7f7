# One executable per study: studies/<name>.cpp -> <name>. studies/common/ is their shared
# plumbing (CSV with provenance header, figures through gnuplot-iostream, progress bar).
file(GLOB CWM_STUDY_COMMON CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/common/*.cpp)
add_library(cwm_study_common STATIC ${CWM_STUDY_COMMON})
target_include_directories(cwm_study_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# gnuplot-iostream.h uses Boost.Filesystem unconditionally (its temporary-file helper) on top of
# Boost.Iostreams. CWM_VERSION is the toolkit version every study CSV header records.
find_package(Boost 1.74 REQUIRED COMPONENTS iostreams filesystem)
target_link_libraries(cwm_study_common PUBLIC cwm_all_layers Boost::iostreams Boost::filesystem CLI11::CLI11)
target_compile_definitions(cwm_study_common PUBLIC CWM_SOURCE_DIR="${CMAKE_SOURCE_DIR}" CWM_VERSION="${PROJECT_VERSION}")

file(GLOB CWM_STUDIES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
set(CWM_STUDY_TARGETS "")
foreach(src ${CWM_STUDIES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE cwm_study_common)
  list(APPEND CWM_STUDY_TARGETS ${name})
endforeach()
set(CWM_STUDY_TARGETS ${CWM_STUDY_TARGETS} PARENT_SCOPE)
# `cwm compare` (lib/cli/cmd_compare.cpp) measures with the studies' own functions.
target_link_libraries(cwm-full PRIVATE cwm_study_common)  # a solver command: in cwm-full only (lib/CMakeLists.txt)
