#include <spdlog/spdlog.h>

#include "glocal/transport/subscriber.h"

namespace glocal::transport::detail {

void ReportDrop(const std::string& topic, std::string_view why, uint64_t count) {
  // Powers of two only: a flood of bad input must not become a flood of log lines.
  if ((count & (count - 1)) == 0) {
    spdlog::warn("topic '{}': dropped a message ({}); {} dropped so far", topic, why, count);
  }
}

}  // namespace glocal::transport::detail
