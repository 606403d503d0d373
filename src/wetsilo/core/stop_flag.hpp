// A process-wide "please stop" flag set by SIGINT / SIGTERM, for long
// commands that should end cleanly (finish the current step, write what is
// complete, remove what is not, exit with a clear message) instead of dying
// half-way through a file.
//
//   install_stop_handlers();          // once, at the start of the command
//   while (...) { if (stop_requested()) break; ... }
//   if (stop_requested()) { ... stop_signal_name() ... }
//
// The handlers only store the signal number (async-signal-safe). A second
// signal of the same kind while a stop is pending restores the default
// action, so pressing Ctrl-C twice still kills a stuck program.
#pragma once

namespace wetsilo {

/// Installs the SIGINT and SIGTERM handlers (idempotent).
void install_stop_handlers();
/// True once SIGINT or SIGTERM has arrived (or request_stop was called).
[[nodiscard]] bool stop_requested();
/// The signal that asked to stop (0 if none or request_stop).
[[nodiscard]] int stop_signal();
/// "SIGINT", "SIGTERM", or "a stop request".
[[nodiscard]] const char* stop_signal_name();
/// Sets the flag by hand (tests, or a command that wants the same path).
void request_stop(int signal_number = 0);
/// Clears the flag (tests).
void reset_stop_flag();

}  // namespace wetsilo
