# Instruction set of the library (WETSILO_ARCH):
#   auto      the widest of avx512 and avx2 that the build machine has
#             (checked by running a probe), else the x86-64 baseline;
#   avx512    AVX-512 F/DQ/VL/BW (the contact laws eight contacts at a time;
#             the binary then needs such a CPU);
#   avx2      AVX2 (four at a time; the binary then needs a CPU with AVX2);
#   portable  the x86-64 baseline (SSE2).
# Never a fused multiply-add (-ffp-contract=off, and -mno-fma with AVX2):
# every operation is then the same IEEE operation whichever is chosen, so all
# give the same bits (the wider sets are faster through wider registers and
# three-operand forms, not through other maths). With AVX-512 the compilers
# keep FMA enabled (clang's AVX-512 requires it), and no contraction and no
# FMA intrinsic means none is emitted.
set(WETSILO_ARCH "auto" CACHE STRING "Instruction set: auto, avx512, avx2 or portable")
set_property(CACHE WETSILO_ARCH PROPERTY STRINGS auto avx512 avx2 portable)

set(_wetsilo_level portable)
if(WETSILO_ARCH STREQUAL "avx512" OR WETSILO_ARCH STREQUAL "avx2")
  set(_wetsilo_level ${WETSILO_ARCH})
elseif(WETSILO_ARCH STREQUAL "auto")
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND NOT CMAKE_CROSSCOMPILING)
    include(CheckCXXSourceRuns)
    set(CMAKE_REQUIRED_QUIET ON)
    check_cxx_source_runs([=[
int main() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") ? 0 : 1;
}]=] WETSILO_HOST_HAS_AVX2)
    check_cxx_source_runs([=[
int main() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
         __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bw") ? 0 : 1;
}]=] WETSILO_HOST_HAS_AVX512)
    unset(CMAKE_REQUIRED_QUIET)
    if(WETSILO_HOST_HAS_AVX512)
      set(_wetsilo_level avx512)
    elseif(WETSILO_HOST_HAS_AVX2)
      set(_wetsilo_level avx2)
    endif()
  endif()
elseif(NOT WETSILO_ARCH STREQUAL "portable")
  message(FATAL_ERROR "WETSILO_ARCH = '${WETSILO_ARCH}': allowed are auto, avx512, avx2, portable")
endif()

set(WETSILO_ARCH_FLAGS -ffp-contract=off)
if(_wetsilo_level STREQUAL "avx512")
  list(APPEND WETSILO_ARCH_FLAGS -mavx2 -mavx512f -mavx512dq -mavx512vl -mavx512bw)
  message(STATUS "wetsilo: AVX-512 without contraction (WETSILO_ARCH=${WETSILO_ARCH})")
elseif(_wetsilo_level STREQUAL "avx2")
  list(APPEND WETSILO_ARCH_FLAGS -mavx2 -mno-fma)
  message(STATUS "wetsilo: AVX2 without FMA (WETSILO_ARCH=${WETSILO_ARCH})")
else()
  message(STATUS "wetsilo: x86-64 baseline (WETSILO_ARCH=${WETSILO_ARCH})")
endif()
