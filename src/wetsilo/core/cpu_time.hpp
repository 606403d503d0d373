// CPU time of the calling thread (the cost a run or a trial reports).
#pragma once

#include <ctime>

namespace wetsilo {

/// CPU seconds of the calling thread.
inline double thread_cpu_seconds() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace wetsilo
