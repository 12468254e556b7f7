cmake_minimum_required(VERSION 3.25)
project(cwm VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

# x86-64-v3 (AVX2 + FMA) is what every machine of this project's kind has; results are
# reproducible bit for bit on one ISA level, so the level is fixed rather than "native".
option(CWM_X86_64_V3 "Compile for x86-64-v3 (AVX2, FMA)" ON)
option(CWM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# libFuzzer targets of the parsers (tests/fuzz/): clang only, in a build dir of their own
# (scripts/fuzz.sh). Every library is then built with coverage instrumentation, and only the
# libraries and the fuzz targets are configured.
option(CWM_FUZZ "Build the libFuzzer targets (tests/fuzz; clang, with CWM_SANITIZE)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
# No errno from the math functions and no trapping floating-point exceptions (nothing here reads
# errno or unmasks a trap): sqrt is then one instruction instead of one plus a branch to a library
# call, and clamps may be evaluated as selects, so per-row algebra loops over a batch vectorise
# (the geodesic drift's coefficients, integrators/substeps/drift.hpp: the same operations per row,
# bit for bit). Neither flag permits reassociation, but if-converted code can contract a
# multiply and an add into one FMA where the branchy code did not. With them some study values
# moved at rounding (the sampling study's flat-oscillator averages in the last bit; the energy
# study's BAOAB on the world model, whose energy error grows to 5e5, in the 12th digit), while the
# convergence, CFL, rotation, Hodge and Laplacian studies and every golden test stayed
# bit-identical. Results are reproducible bit for bit per build configuration, as with -march.
add_compile_options(-fno-math-errno -fno-trapping-math)
# Eigen's matrix products block their loops by the cache sizes it reads from cpuid at run time,
# and the block size along the inner dimension sets the order in which a dot product is summed.
# So one binary gave other last digits on a machine with a 48 KiB L1 than on one with 32 KiB (the
# world model's rollout, every world-model study CSV, and training at O(1) after many steps). The
# sizes are fixed instead of queried, to the values of the machine that made the committed
# results (32 KiB L1; L2 and L3 do not bind at this toolkit's matrix sizes): results are then the
# same bytes on every machine of one ISA level (tests/core/eigen_blocking_test.cpp checks the
# values in force; scripts/check-results.sh compares a re-run with the committed results).
add_compile_definitions(EIGEN_NO_CPUID EIGEN_DEFAULT_L1_CACHE_SIZE=32768
                        EIGEN_DEFAULT_L2_CACHE_SIZE=524288 EIGEN_DEFAULT_L3_CACHE_SIZE=33554432)
if(CWM_X86_64_V3 AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  add_compile_options(-march=x86-64-v3)
endif()
if(CWM_SANITIZE)
  # The instrumentation changes where g++ contracts a multiply and an add into an FMA, and not
  # alike in the double and the ceres::Jet code paths; with contraction off every operation rounds
  # once in both, so tests that compare them bit for bit test the code, not the optimiser
  # (AnalyticFields.SpecsBuildJetFields fails under ASan or UBSan with contraction, passes without).
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
                      -ffp-contract=off)
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(CWM_SANITIZED=1)
endif()
if(CWM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CWM_FUZZ needs clang (libFuzzer): CXX=clang++-14 cmake ... -DCWM_FUZZ=ON")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Ceres REQUIRED)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS iostreams)
find_package(SUNDIALS REQUIRED)
# Open MPI (Debian's libopenmpi-dev) through CMake's FindMPI, C API only: with it the studies,
# `cwm compare` and training distribute their items over MPI ranks (lib/distributed); without it
# the same interface has one rank, and everything builds and runs as a single process. The
# project is C++ only, so FindMPI's CXX component is asked for with the (deprecated) C++ bindings
# skipped: MPI::MPI_CXX is then the C API, called from C++.
set(MPI_CXX_SKIP_MPICXX TRUE)
find_package(MPI COMPONENTS CXX QUIET)
option(CWM_MPI "Distribute over MPI ranks (Open MPI; lib/distributed)" ${MPI_CXX_FOUND})
if(CWM_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "CWM_MPI=ON but no MPI C library was found (apt-get install libopenmpi-dev openmpi-bin)")
endif()

# Random123 is header-only; Debian ships it without a CMake package.
find_path(RANDOM123_INCLUDE_DIR Random123/philox.h REQUIRED)

# The golden vectors live beside the repository (../shared/golden); tests find them here.
set(CWM_GOLDEN_DIR "${CMAKE_SOURCE_DIR}/../shared/golden" CACHE PATH "golden vectors")

enable_testing()
include(cmake/cwm_layers.cmake)
include(cmake/cwm_helpers.cmake)

add_subdirectory(lib)
add_subdirectory(integrators)
if(CWM_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()
# The Python module `cwm` (pybind11, numpy): ON when Debian's pybind11-dev is installed. It is
# built for Debian's interpreter (/usr/bin/python3, with python3-numpy and python3-pytest) even
# when another python3 comes first on PATH; pybind11 finds it through CMake's FindPython.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 CONFIG QUIET)
option(CWM_WITH_PYTHON "Build the Python module (lib/python)" ${pybind11_FOUND})
if(CWM_WITH_PYTHON)
  add_subdirectory(lib/python)
endif()
add_subdirectory(studies)
add_subdirectory(tests)
add_subdirectory(paper)
include(cmake/cwm_package.cmake)
