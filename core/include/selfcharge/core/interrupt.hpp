#pragma once
// SIGINT / SIGTERM as a request to stop: long runs check it between steps,
// write their checkpoint and exit non-zero instead of dying mid-write.
#include <string>

namespace selfcharge {
// Installs handlers that only record the signal (async-signal-safe), and
// ignores SIGPIPE (a write to a closed pipe fails with EPIPE instead).
void install_interrupt_handlers();
// The signal received (SIGINT, SIGTERM), or 0.
int interrupt_signal();
// "SIGINT", "SIGTERM" or "signal N" for the signal received.
std::string interrupt_signal_name();
// Throws RuntimeError "interrupted by SIGINT <during>" when a signal has been
// received; a no-op otherwise. `during` says where and what is kept, e.g.
// "while reading frame 120 of v.avi; nothing was written".
void throw_if_interrupted(const std::string& during);
}  // namespace selfcharge
