#include "glocal/common/time.h"

#include <cinttypes>
#include <cstdio>
#include <cstdlib>

namespace glocal {

std::string SimTime::ToString() const {
  char buffer[48];
  const int64_t abs_ns = ns_ < 0 ? -ns_ : ns_;
  std::snprintf(buffer, sizeof(buffer), "%s%" PRId64 ".%09" PRId64 " s", ns_ < 0 ? "-" : "",
                abs_ns / 1000000000, abs_ns % 1000000000);
  return buffer;
}

}  // namespace glocal
