#pragma once

#include <string>

#include "glocal/app/mission.h"

namespace glocal::launcher {

// A docker compose file with one service per process of the mission. Every service runs
// ComponentCommand() — the launcher's own command — inside the image; all share the first
// service's IPC namespace (shared-memory transport, large /dev/shm) and network namespace,
// which has no interface but loopback, so DDS cannot leave it.
std::string ComposeFile(const app::Mission& mission, const std::string& mission_argument);

}  // namespace glocal::launcher
