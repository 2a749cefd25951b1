// Programmer-error checks: on in debug and test builds, compiled out in release.
// User input is never checked with this; it gets a Status value (see engine/base/status.h).
#pragma once

#include <cstdio>
#include <cstdlib>

#if defined(RUNOUT_ENABLE_ASSERTS)
#define RUNOUT_ASSERT(cond)                                                             \
  do {                                                                                  \
    if (!(cond)) {                                                                      \
      std::fprintf(stderr, "%s:%d: assertion failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                     \
    }                                                                                   \
  } while (0)
#else
#define RUNOUT_ASSERT(cond) ((void)0)
#endif
