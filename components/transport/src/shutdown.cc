#include "glocal/transport/shutdown.h"

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <mutex>
#include <thread>

#include <pthread.h>

namespace glocal::transport {

namespace {
std::atomic<int> g_signal{0};
}

std::stop_source& StopOnSignals() {
  static std::stop_source source;
  static std::once_flag once;
  std::call_once(once, [] {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
    std::thread([set] {
      for (;;) {
        int signal = 0;
        if (sigwait(&set, &signal) != 0) continue;
        g_signal.store(signal);
        source.request_stop();
      }
    }).detach();
  });
  return source;
}

int StopSignal() { return g_signal.load(); }

}  // namespace glocal::transport
