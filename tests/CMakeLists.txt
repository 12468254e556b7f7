# Every tests/**/*_test.cpp is one GoogleTest executable; every tests/bench/*_bench.cpp one
# Google Benchmark executable (benchmarks are run by hand, never as tests).
# In a sanitized build, the processes mpirun starts report Open MPI's own leaks at MPI_Finalize:
# the tests that run executables under mpirun get LSan suppressions naming Open MPI's libraries
# only (sanitize/lsan-openmpi.supp says why), with the slow unwinding that reaches their frames
# (appended to the caller's LSAN_OPTIONS; ASan reads common flags from LSAN_OPTIONS too).
set(CWM_MPIRUN_TESTS cli_train_ranks_test)
set(CWM_MPIRUN_ENVIRONMENT "")
if(CWM_SANITIZE AND CWM_MPI)
  set(CWM_MPIRUN_ENVIRONMENT
      "LSAN_OPTIONS=string_append::suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitize/lsan-openmpi.supp:fast_unwind_on_malloc=0")
endif()

file(GLOB_RECURSE CWM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src ${CWM_TESTS})
  get_filename_component(name ${src} NAME_WE)
  set(environment "")
  if(name IN_LIST CWM_MPIRUN_TESTS)
    set(environment ENVIRONMENT_MODIFICATION "${CWM_MPIRUN_ENVIRONMENT}")
  endif()
  if(src MATCHES "/tests/studies/")
    cwm_add_test(${name} ${src} LIBS cwm_integrators cwm_study_common ${environment})
    if(CWM_STUDY_TARGETS)
      add_dependencies(${name} ${CWM_STUDY_TARGETS})  # smoke tests run the study executables
    endif()
  else()
    cwm_add_test(${name} ${src} LIBS cwm_integrators ${environment})
  endif()
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(${name} cwm cwm-full)  # tests may run the CLI
endforeach()

file(GLOB CWM_BENCHES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*_bench.cpp)
foreach(src ${CWM_BENCHES})
  get_filename_component(name ${src} NAME_WE)
  cwm_add_benchmark(${name} ${src} LIBS cwm_integrators)
  add_dependencies(${name} cwm cwm-full)  # process_bench spawns the CLI
endforeach()

# Stress near the boundary of the ball (a program with a quick ctest size; scripts/stress.sh).
add_subdirectory(stress)

# The CMake package: install this build, then configure, build and run a consumer project
# against the installed tree (tests/package/).
add_test(NAME cmake_package
         COMMAND ${CMAKE_COMMAND} -DBIN=${CMAKE_BINARY_DIR} -DSRC=${CMAKE_SOURCE_DIR} -DGOLDEN=${CWM_GOLDEN_DIR}
                 -DGENERATOR=${CMAKE_GENERATOR} -P ${CMAKE_CURRENT_SOURCE_DIR}/package/run_consumer.cmake)
set_tests_properties(cmake_package PROPERTIES TIMEOUT 600)

# The layering test: every include between source folders runs down the layers of
# cmake/layers.txt and no folders include each other in a cycle (scripts/check_layers.py); and
# the checker's own test, that it rejects an upward include, an unplaced folder and a cycle.
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter)
add_test(NAME layers COMMAND ${Python_EXECUTABLE} ${CMAKE_SOURCE_DIR}/scripts/check_layers.py --root ${CMAKE_SOURCE_DIR})
add_test(NAME layers_checker COMMAND ${Python_EXECUTABLE} ${CMAKE_SOURCE_DIR}/scripts/check_layers.py --self-test)

# With Open MPI (-DCWM_MPI=ON): two quick studies, the sampling budget and `cwm compare` run as one
# process and under mpirun with R = 1, 2 and 3 ranks, and every output file must be the same
# bytes (tests/distributed/same_bytes_over_ranks.py; compare's measured CPU columns and the CPU
# figure left out). mpirun refuses root unless told, and CI may run as root.
if(CWM_MPI)
  set(CWM_SAME_BYTES ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/distributed/same_bytes_over_ranks.py
                     --mpirun ${MPIEXEC_EXECUTABLE} --ranks 1 2 3)
  add_test(NAME mpi_rotation_same_bytes
           COMMAND ${CWM_SAME_BYTES} --work ${CMAKE_BINARY_DIR}/mpi_same_bytes/rotation
                   -- $<TARGET_FILE:rotation> --quick --threads 1 --out-dir {out})
  add_test(NAME mpi_sampling_budget_same_bytes
           COMMAND ${CWM_SAME_BYTES} --work ${CMAKE_BINARY_DIR}/mpi_same_bytes/sampling
                   -- $<TARGET_FILE:sampling> --quick --threads 1 --particle-steps 200000 --out-dir {out})
  add_test(NAME mpi_compare_same_bytes
           COMMAND ${CWM_SAME_BYTES} --work ${CMAKE_BINARY_DIR}/mpi_same_bytes/compare
                   --skip-files "work_precision_cpu.*" --skip-columns cpu_ns_per_particle_step cpu_seconds
                   -- $<TARGET_FILE:cwm> compare BAOAB OBABO "B A O" --field harmonic:omega=2 --quick --h 0.5
                   --threads 1 --out-dir {out})
  add_test(NAME mpi_risk_metric_same_bytes
           COMMAND ${CWM_SAME_BYTES} --work ${CMAKE_BINARY_DIR}/mpi_same_bytes/risk_metric
                   -- $<TARGET_FILE:risk_metric> --quick --threads 1 --out-dir {out})
  # The ranks other than 0 write nothing anywhere: rotation reads a CSV it wrote back after its
  # sweep, which they hold in memory (studies/common/memory_files.hpp); each rank's TMPDIR is
  # watched with inotify while the run lasts (tests/distributed/nonroot_writes_nothing.py).
  add_test(NAME mpi_nonroot_writes_nothing
           COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/distributed/nonroot_writes_nothing.py
                   --mpirun ${MPIEXEC_EXECUTABLE} --ranks 2 --work ${CMAKE_BINARY_DIR}/mpi_nonroot_writes_nothing
                   -- $<TARGET_FILE:rotation> --quick --threads 1 --out-dir {out})
  set_tests_properties(mpi_rotation_same_bytes mpi_sampling_budget_same_bytes mpi_compare_same_bytes
                       mpi_risk_metric_same_bytes mpi_nonroot_writes_nothing PROPERTIES
                       ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1"
                       TIMEOUT 300 PROCESSORS 2)
  if(CWM_MPIRUN_ENVIRONMENT)
    set_tests_properties(mpi_rotation_same_bytes mpi_sampling_budget_same_bytes mpi_compare_same_bytes PROPERTIES
                         ENVIRONMENT_MODIFICATION "${CWM_MPIRUN_ENVIRONMENT}")
  endif()
endif()
