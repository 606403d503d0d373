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
