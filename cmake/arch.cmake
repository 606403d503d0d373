# Instruction set of the library (WETSILO_ARCH):
#   auto      AVX2 when the build machine has it (checked by running a probe),
#             else the x86-64 baseline;
#   avx2      AVX2 (the binary then needs a CPU with AVX2);
#   portable  the x86-64 baseline (SSE2).
# Never fused multiply-add (-mno-fma, -ffp-contract=off): every operation is
# then the same IEEE operation whichever is chosen, so all give the same bits
# (AVX2 is faster through its three-operand forms, not through other maths).
set(WETSILO_ARCH "auto" CACHE STRING "Instruction set: auto, avx2 or portable")
set_property(CACHE WETSILO_ARCH PROPERTY STRINGS auto avx2 portable)

set(_wetsilo_avx2 OFF)
if(WETSILO_ARCH STREQUAL "avx2")
  set(_wetsilo_avx2 ON)
elseif(WETSILO_ARCH STREQUAL "auto")
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND NOT CMAKE_CROSSCOMPILING)
    include(CheckCXXSourceRuns)
    set(CMAKE_REQUIRED_QUIET ON)
    check_cxx_source_runs([=[
int main() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") ? 0 : 1;
}]=] WETSILO_HOST_HAS_AVX2)
    unset(CMAKE_REQUIRED_QUIET)
    set(_wetsilo_avx2 ${WETSILO_HOST_HAS_AVX2})
  endif()
elseif(NOT WETSILO_ARCH STREQUAL "portable")
  message(FATAL_ERROR "WETSILO_ARCH = '${WETSILO_ARCH}': allowed are auto, avx2, portable")
endif()

set(WETSILO_ARCH_FLAGS -ffp-contract=off)
if(_wetsilo_avx2)
  list(APPEND WETSILO_ARCH_FLAGS -mavx2 -mno-fma)
  message(STATUS "wetsilo: AVX2 without FMA (WETSILO_ARCH=${WETSILO_ARCH})")
else()
  message(STATUS "wetsilo: x86-64 baseline (WETSILO_ARCH=${WETSILO_ARCH})")
endif()
