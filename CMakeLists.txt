cmake_minimum_required(VERSION 3.25)
project(wetsilo VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(WETSILO_WERROR "Treat warnings as errors" ON)
option(WETSILO_BUILD_TESTS "Build the test suite" ON)
option(WETSILO_BUILD_BENCH "Build the benchmarks" ON)
option(WETSILO_FUZZ "Build the libFuzzer targets (clang only)" OFF)
set(WETSILO_SANITIZE "" CACHE STRING "Sanitizers, e.g. address,undefined")

include(cmake/warnings.cmake)
include(cmake/dependencies.cmake)
include(cmake/arch.cmake)

# One library holds every room (core .. study); the include rules between
# rooms are kept by scripts/check_layers.sh (the ctest tests layers_hold and
# layers_refuse_a_planted_include), not by separate targets, so that adding a
# file never means editing this list.
file(GLOB_RECURSE WETSILO_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/wetsilo/*.cpp)
add_library(wetsilo_lib STATIC ${WETSILO_SOURCES})
target_include_directories(wetsilo_lib PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(wetsilo_lib PUBLIC wetsilo_deps)
# sqrt without the errno branch: same results, a shorter inner loop.
target_compile_options(wetsilo_lib PRIVATE -fno-math-errno)
target_compile_options(wetsilo_lib PUBLIC ${WETSILO_ARCH_FLAGS})
wetsilo_set_warnings(wetsilo_lib)

file(GLOB WETSILO_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/apps/wetsilo/*.cpp)
add_executable(wetsilo ${WETSILO_APP_SOURCES})
target_link_libraries(wetsilo PRIVATE wetsilo_lib)
wetsilo_set_warnings(wetsilo)

if(WETSILO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(WETSILO_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(WETSILO_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
