find_package(GTest REQUIRED)
file(GLOB_RECURSE WETSILO_TEST_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/physics/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/regression/*.cpp)
add_executable(wetsilo_tests ${WETSILO_TEST_SOURCES})
target_link_libraries(wetsilo_tests PRIVATE wetsilo_lib GTest::gtest GTest::gtest_main)
target_include_directories(wetsilo_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(wetsilo_tests PRIVATE
  WETSILO_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  WETSILO_BINARY="$<TARGET_FILE:wetsilo>")
add_dependencies(wetsilo_tests wetsilo)
wetsilo_set_warnings(wetsilo_tests)
include(GoogleTest)
gtest_discover_tests(wetsilo_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)

# A test program of its own: for code that changes the program's tables (a
# contact law registered by a test must not change the laws the other tests
# see).
function(wetsilo_own_test_program name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE wetsilo_lib GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  wetsilo_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endfunction()
# A contact law added in the test tree alone: its file, and this line.
wetsilo_own_test_program(wetsilo_own_law_tests law/test_own_law.cpp)
add_subdirectory(mpi)
if(MPI_C_FOUND AND MPIEXEC_EXECUTABLE)
  # test_study_cli.cpp also runs `mpirun -np 2 wetsilo study` against --jobs 1.
  target_compile_definitions(wetsilo_tests PRIVATE WETSILO_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()

# The layering of src/wetsilo/ and apps/ (scripts/check_layers.sh), and that
# the check fails on a planted forbidden include.
add_test(NAME layers_hold COMMAND ${CMAKE_SOURCE_DIR}/scripts/check_layers.sh ${CMAKE_SOURCE_DIR})
add_test(NAME layers_refuse_a_planted_include
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/planted_include.sh ${CMAKE_SOURCE_DIR})
