#include "wetsilo/core/stop_flag.hpp"

#include <signal.h>

#include <csignal>

#include <atomic>

namespace wetsilo {
namespace {

// volatile sig_atomic_t is what the C++ standard allows a handler to write;
// the lock-free atomic is for the threads that read it.
volatile std::sig_atomic_t g_signal = 0;
std::atomic<bool> g_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void wetsilo_stop_flag_handler(int sig) {
  if (g_requested.load(std::memory_order_relaxed) && g_signal == sig) {
    // A second identical signal: give up being polite.
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  g_signal = sig;
  g_requested.store(true, std::memory_order_relaxed);
}

}  // namespace

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = wetsilo_stop_flag_handler;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a blocking read returns EINTR
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool stop_requested() { return g_requested.load(std::memory_order_relaxed); }

int stop_signal() { return static_cast<int>(g_signal); }

const char* stop_signal_name() {
  switch (g_signal) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    default: return "a stop request";
  }
}

void request_stop(int signal_number) {
  g_signal = signal_number;
  g_requested.store(true, std::memory_order_relaxed);
}

void reset_stop_flag() {
  g_requested.store(false, std::memory_order_relaxed);
  g_signal = 0;
}

}  // namespace wetsilo
