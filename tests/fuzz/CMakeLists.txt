# libFuzzer targets (clang only): configure with the `fuzz` preset.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "WETSILO_FUZZ needs clang (libFuzzer): use the 'fuzz' preset")
endif()

# Coverage feedback from the library too, not only from the target's own file.
target_compile_options(wetsilo_lib PRIVATE -fsanitize=fuzzer-no-link)

add_executable(fuzz_config fuzz_config.cpp)
target_link_libraries(fuzz_config PRIVATE wetsilo_lib)
target_include_directories(fuzz_config PRIVATE ${CMAKE_SOURCE_DIR}/tests)
target_compile_options(fuzz_config PRIVATE -fsanitize=fuzzer)
target_link_options(fuzz_config PRIVATE -fsanitize=fuzzer)
wetsilo_set_warnings(fuzz_config)
