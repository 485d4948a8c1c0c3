#include "selfcharge/core/interrupt.hpp"

#include <csignal>

#include "selfcharge/core/error.hpp"

namespace selfcharge {
namespace {
volatile std::sig_atomic_t g_signal = 0;
extern "C" void record_signal(int sig) { g_signal = sig; }
}  // namespace

void install_interrupt_handlers() {
  std::signal(SIGINT, record_signal);
  std::signal(SIGTERM, record_signal);
  // Writes to a closed pipe (`selfcharge fit x.csv | head -1`, a gnuplot
  // that died) fail with EPIPE and are reported, instead of killing the
  // process without a word.
  std::signal(SIGPIPE, SIG_IGN);
}

void raise_interrupt(int sig) { g_signal = sig; }
void clear_interrupt() { g_signal = 0; }

int interrupt_signal() { return static_cast<int>(g_signal); }

std::string interrupt_signal_name() {
  switch (interrupt_signal()) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    default: return "signal " + std::to_string(interrupt_signal());
  }
}

void throw_if_interrupted(const std::string& during) {
  if (interrupt_signal() != 0) throw RuntimeError("interrupted by " + interrupt_signal_name() + " " + during);
}

}  // namespace selfcharge
