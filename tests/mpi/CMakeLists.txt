# A small MPI driver for the study layer; built only when MPI was found.
# Registered as a ctest test that starts it on 3 ranks (1 master, 2 workers).
if(MPI_C_FOUND)
  add_executable(wetsilo_mpi_check mpi_check.cpp)
  target_include_directories(wetsilo_mpi_check PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../unit)
  target_link_libraries(wetsilo_mpi_check PRIVATE wetsilo_lib)
  wetsilo_set_warnings(wetsilo_mpi_check)
  add_test(NAME study_mpi_matches_threads
    COMMAND ${MPIEXEC_EXECUTABLE} --allow-run-as-root --oversubscribe ${MPIEXEC_NUMPROC_FLAG} 3
            $<TARGET_FILE:wetsilo_mpi_check> ${CMAKE_CURRENT_BINARY_DIR}/mpi_check_out)
  set_tests_properties(study_mpi_matches_threads PROPERTIES TIMEOUT 120)
endif()
if(MPI_C_FOUND AND WETSILO_SANITIZE)
  # Open MPI's runtime (libmpi and its dlopen'ed plugins, unloaded before
  # exit, so unnamed in reports) leaks at exit; ASan and UBSan still check
  # everything else in this test, and LeakSanitizer every other test.
  set_tests_properties(study_mpi_matches_threads PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
endif()
