#pragma once
// SIGINT / SIGTERM as a request to stop: long runs check it between steps,
// write their checkpoint and exit non-zero instead of dying mid-write.
namespace selfcharge {
// Installs handlers that only record the signal (async-signal-safe).
void install_interrupt_handlers();
// The signal received (SIGINT, SIGTERM), or 0.
int interrupt_signal();
}  // namespace selfcharge
