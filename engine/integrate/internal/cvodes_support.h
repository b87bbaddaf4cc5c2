// Small CVODES helpers shared by verify.cc and transition.cc: the continuous model's right-hand
// side and Jacobian, written once, and the error plumbing. Internal: include only from .cc files.
#pragma once

#include <cstdlib>
#include <exception>
#include <string>

#include <Eigen/Core>
#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "engine/dynamics/dynamics.h"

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

// X' = [q'; f(q, q', tau, m_l)] (Eq. 8) at the state y (2n) into ydot, f through `qdd` (n).
// Returns 1 (recoverable: CVODES retries with a smaller step) when f is not finite, with the
// reason in *error, else 0. Exceptions propagate to the callback (NoteCallbackException).
inline int StateDerivative(const Model& model, DynamicsData& data, N_Vector y, const Eigen::VectorXd& tau,
                           double m_l, Eigen::VectorXd& qdd, N_Vector ydot, std::string* error) {
  const int n = model.dof();
  Eigen::Map<const Eigen::VectorXd> x(N_VGetArrayPointer(y), 2 * n);
  Eigen::Map<Eigen::VectorXd> dx(N_VGetArrayPointer(ydot), 2 * n);
  ForwardDynamics(model, data, x.head(n), x.tail(n), tau, m_l, qdd);
  if (!qdd.allFinite()) {
    *error = "the forward dynamics is not finite (a singular mass matrix?)";
    return 1;
  }
  dx.head(n) = x.tail(n);
  dx.tail(n) = qdd;
  return 0;
}

// dX'/dX = [[0, I], [df/dq, df/dq']] into the dense matrix `jac` (2n x 2n, column-major).
inline void StateJacobian(const Eigen::MatrixXd& d_q, const Eigen::MatrixXd& d_qd, SUNMatrix jac) {
  const Eigen::Index n = d_q.rows();
  Eigen::Map<Eigen::MatrixXd> J(SUNDenseMatrix_Data(jac), 2 * n, 2 * n);
  J.setZero();
  J.topRightCorner(n, n).setIdentity();
  J.bottomLeftCorner(n, n) = d_q;
  J.bottomRightCorner(n, n) = d_qd;
}

// Inside a callback's catch (...): the exception in flight as "<where> threw: <what>" (CVODES
// callbacks must not throw; they return -1 and the caller reports this).
inline void NoteCallbackException(const char* where, std::string* error) {
  try {
    throw;
  } catch (const std::exception& e) {
    *error = std::string(where) + " threw: " + e.what();
  } catch (...) {
    *error = std::string(where) + " threw an unknown exception";
  }
}

}  // namespace dlcc::engine::internal
