// DLCC_DEMAND: an always-on check for conditions that only a bug in dlcc can break.
// Bad input is never checked with it: input is validated in jobs/ and reported as problems.
#pragma once

#include <cstdio>
#include <cstdlib>

#define DLCC_DEMAND(condition)                                                        \
  do {                                                                                \
    if (!(condition)) {                                                               \
      std::fprintf(stderr, "dlcc: internal check failed: %s (%s:%d)\n", #condition, \
                   __FILE__, __LINE__);                                               \
      std::abort();                                                                   \
    }                                                                                 \
  } while (false)
