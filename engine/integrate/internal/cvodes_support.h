// Small CVODES helpers shared by verify.cc and transition.cc. Internal: include only from .cc
// files that already include CVODES.
#pragma once

#include <cstdlib>
#include <string>

#include <cvodes/cvodes.h>

namespace dlcc::engine::internal {

// CVODES error handler that keeps the last message in `Problem::cvode_error` instead of
// printing it (install with CVodeSetErrHandlerFn(memory, CaptureCvodesError<Problem>, &problem)).
template <typename Problem>
void CaptureCvodesError(int, const char*, const char* function, char* message, void* user) {
  auto* p = static_cast<Problem*>(user);
  p->cvode_error = std::string(function != nullptr ? function : "CVODES") + ": " +
                   (message != nullptr ? message : "");
}

// The symbolic name of a CVODES return flag ("CV_TOO_MUCH_WORK").
inline std::string CvodesFlagName(int flag) {
  char* name = CVodeGetReturnFlagName(flag);  // malloc'ed by SUNDIALS 6
  std::string text = name != nullptr ? name : std::to_string(flag);
  std::free(name);
  return text;
}

}  // namespace dlcc::engine::internal
