#include "src/common/stop_signal.h"

#include <atomic>
#include <csignal>

namespace aos {

namespace {

// Lock-free, so that the handler may write it (async-signal-safe).
std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void on_stop_signal(int signal) {
  g_stop.store(true);
  std::signal(signal, SIG_DFL);  // a second one ends the process
}

}  // namespace

void install_stop_handler() {
  std::signal(SIGTERM, on_stop_signal);
  std::signal(SIGINT, on_stop_signal);
}

void restore_default_stop_handler() {
  std::signal(SIGTERM, SIG_DFL);
  std::signal(SIGINT, SIG_DFL);
  if (g_stop.exchange(false)) std::raise(SIGTERM);
}

bool stop_requested() { return g_stop.load(); }

void set_stop_requested(bool requested) { g_stop.store(requested); }

}  // namespace aos
