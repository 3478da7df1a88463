#pragma once

// Invariant checks that stay on in release builds: a violated one means a caller bug, and
// scoring a run against the wrong grid must never pass silently.

#include <cstdlib>
#include <iostream>

#define GLOCAL_EVAL_CHECK(condition, message)                                           \
  do {                                                                                  \
    if (!(condition)) {                                                                 \
      std::cerr << "glocal::evaluation: " << __FILE__ << ":" << __LINE__ << ": check '" \
                << #condition << "' failed: " << message << std::endl;                  \
      std::abort();                                                                     \
    }                                                                                   \
  } while (false)
