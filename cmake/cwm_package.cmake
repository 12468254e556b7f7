# The CMake package for C++ users. `cmake --install <build> --prefix P` puts the layer libraries,
# the headers (P/include/cwm), the `cwm` and `cwm-full` executables and an exported cwmConfig.cmake
# under P, so that another project can write
#   find_package(cwm 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE cwm::model cwm::integrators)
# One imported target per layer of cmake/layers.txt, each linking the layers below it:
# cwm::core (scalar types, geometry, I/O, Philox draws), cwm::integrators (schemes, sub-steps,
# analytic fields), cwm::model (networks, the world model, losses, gradients, training, data),
# cwm::runs (a scheme run on a field spec), cwm::reference (SUNDIALS and Odeint reference
# solvers and the reference run of a field spec) and cwm::fits (Ceres Hodge fits,
# identification). The headers are templates, so a consumer compiles them itself: the package
# hands it the flags every result here depends on (the ISA level and the pinned Eigen blocking of
# the top-level CMakeLists.txt, and no errno from the math functions), so its rollouts are the
# same bytes as the CLI's. tests/package/ builds a consumer against an installed tree.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(CWM_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/cwm)
set(CWM_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/cwm)

foreach(layer core integrators model runs reference fits)
  add_library(cwm::${layer} ALIAS cwm_${layer})
  set_target_properties(cwm_${layer} PROPERTIES EXPORT_NAME ${layer})
endforeach()
target_include_directories(cwm_core INTERFACE $<INSTALL_INTERFACE:${CWM_INSTALL_INCLUDEDIR}>)
target_compile_definitions(cwm_core INTERFACE
  "$<INSTALL_INTERFACE:EIGEN_NO_CPUID;EIGEN_DEFAULT_L1_CACHE_SIZE=32768;EIGEN_DEFAULT_L2_CACHE_SIZE=524288;EIGEN_DEFAULT_L3_CACHE_SIZE=33554432>")
target_compile_options(cwm_core INTERFACE "$<INSTALL_INTERFACE:-fno-math-errno;-fno-trapping-math>")
if(CWM_X86_64_V3 AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_compile_options(cwm_core INTERFACE $<INSTALL_INTERFACE:-march=x86-64-v3>)
endif()
target_compile_features(cwm_core INTERFACE cxx_std_20)
# A sanitized build's static libraries call into the sanitizer runtimes, so a consumer of that
# install must link them too (the package test runs in scripts/sanitize.sh's build).
if(CWM_SANITIZE)
  target_link_options(cwm_core INTERFACE $<INSTALL_INTERFACE:-fsanitize=address,undefined>)
endif()

install(TARGETS cwm_core cwm_integrators cwm_model cwm_runs cwm_reference cwm_fits ${CWM_RANK_LIBRARIES} EXPORT cwmTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS cwm cwm-full RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${CMAKE_SOURCE_DIR}/lib/ DESTINATION ${CWM_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.hpp" PATTERN "cli" EXCLUDE PATTERN "python" EXCLUDE)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/integrators DESTINATION ${CWM_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.hpp")
install(EXPORT cwmTargets NAMESPACE cwm:: DESTINATION ${CWM_INSTALL_CMAKEDIR})
configure_package_config_file(${CMAKE_SOURCE_DIR}/cmake/cwmConfig.cmake.in ${CMAKE_BINARY_DIR}/cwmConfig.cmake
                              INSTALL_DESTINATION ${CWM_INSTALL_CMAKEDIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/cwmConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/cwmConfig.cmake ${CMAKE_BINARY_DIR}/cwmConfigVersion.cmake
        DESTINATION ${CWM_INSTALL_CMAKEDIR})
