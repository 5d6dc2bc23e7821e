#include "src/engine/stop_signal.h"

#include <atomic>
#include <csignal>

namespace shearcell {
namespace {

std::atomic<int> g_stop_signal{0};

extern "C" void handle_stop_signal(int sig) {
  g_stop_signal.store(sig);
}

}  // namespace

void install_stop_handlers() {
  std::signal(SIGINT, handle_stop_signal);
  std::signal(SIGTERM, handle_stop_signal);
}

int requested_stop_signal() {
  return g_stop_signal.load();
}

}  // namespace shearcell
