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
// Records `sig` as the handlers above do (async-signal-safe): a host that
// catches the signal itself (the Python module, python/) stops a job this way.
void raise_interrupt(int sig);
// Forgets the signal received, so a host can run another job in the same process.
void clear_interrupt();
}  // namespace selfcharge
