// Helpers of the tests that verify trajectories (engine/integrate/verify.h): the worst violation
// of a kind, and a report of a verification printed with the test's output.
#pragma once

#include <cstdio>
#include <string>

#include "engine/integrate/verify.h"

namespace dlcc::engine {

inline const Violation* Find(const VerifyResult& r, const std::string& kind) {
  for (const Violation& v : r.worst) {
    if (ToString(v.kind) == kind) return &v;
  }
  return nullptr;
}

inline void Print(const char* label, const VerifyResult& r) {
  std::printf("%s: ok %d, final-state error %.3e (q %.3e rad, qd %.3e rad/s), %ld steps, %ld rhs, "
              "%ld jac, %ld err-test fails, %.3f s\n",
              label, r.integrated(), r.final_state_error,
              r.final_q_error_rad.size() ? r.final_q_error_rad.cwiseAbs().maxCoeff() : 0.0,
              r.final_qd_error_rad_s.size() ? r.final_qd_error_rad_s.cwiseAbs().maxCoeff() : 0.0,
              r.steps, r.rhs_evaluations, r.jacobian_evaluations, r.error_test_failures, r.time_s);
  for (const Violation& v : r.worst) {
    std::printf("  worst %-12s %+.6e joint %d %s at t = %.4f s\n", ToString(v.kind), v.value,
                v.joint, ToString(v.side), v.time_s);
  }
}

}  // namespace dlcc::engine
