#include "engine/integrate/internal/cvodes_support.h"
#include "engine/integrate/transition.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <sstream>
#include <utility>
#include <vector>

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "engine/dynamics/dynamics.h"
#include "engine/util/option_checks.h"

namespace dlcc::engine {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// What the CVODES callbacks see: the dynamics workspace, the held torque and payload, a cache of
// the derivatives at the last state they were evaluated at, and the last error an exception or
// CVODES itself reported (exceptions never cross the C callbacks).
struct Problem {
  const Model* model = nullptr;
  int n = 0;
  DynamicsData data;
  ForwardDynamicsJacobians derivatives;
  // The torque at time t of the interval: tau_start, plus (linear hold) ramp * t.
  VectorXd tau_start, ramp, tau, qdd;
  bool linear = false;
  double ramp_s = 1.0;  // the interval's length (linear hold)
  double m_l = 0.0;
  // The interval's start in the trajectory's time (s): the driven joints (model.h) are evaluated
  // at t0_s + t.
  double t0_s = 0.0;
  bool driven = false;  // the model has driven joints: the dynamics depend on time
  // The state and time `derivatives` belong to; valid only when derivatives_valid.
  VectorXd derivatives_at;
  double derivatives_t = 0.0;
  bool derivatives_valid = false;
  std::string callback_error;  // from an exception in a callback
  std::string cvode_error;     // the last message CVODES reported

  explicit Problem(const Model& m)
      : model(&m),
        n(m.dof()),
        data(m),
        derivatives(m.dof()),
        tau_start(m.dof()),
        ramp(VectorXd::Zero(m.dof())),
        tau(m.dof()),
        qdd(m.dof()),
        driven(!m.driven.empty()),
        derivatives_at(2 * m.dof()) {}

  // tau at time t.
  void TorqueAt(double t) {
    if (linear) tau = tau_start + ramp * t;
  }

  // ForwardDynamicsDerivatives at (t, x (2n)), reused when both are bit-for-bit the last: the
  // staggered sensitivity corrector calls the sensitivity RHS repeatedly at one corrected state.
  // Returns false when a derivative is not finite.
  bool DerivativesAt(double t, const double* x) {
    if (!derivatives_valid || ((linear || driven) && t != derivatives_t) ||
        std::memcmp(derivatives_at.data(), x, sizeof(double) * 2 * n) != 0) {
      derivatives_valid = false;
      TorqueAt(t);
      data.SetTime(*model, t0_s + t);
      derivatives_t = t;
      Eigen::Map<const VectorXd> state(x, 2 * n);
      ForwardDynamicsDerivatives(*model, data, state.head(n), state.tail(n), tau, m_l,
                                 &derivatives);
      derivatives_at = state;
      derivatives_valid = true;
    }
    return derivatives.qdd.allFinite() && derivatives.d_q.allFinite() &&
           derivatives.d_qd.allFinite() && derivatives.d_tau.allFinite() &&
           derivatives.d_m_l.allFinite();
  }
};

void NoteException(Problem* p, const char* where) { internal::NoteCallbackException(where, &p->callback_error); }

// X' = [q'; f(q, q', tau, m_l)]. Returns 1 (recoverable: CVODES retries with a smaller step) when
// f is not finite, -1 after an exception.
int Rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
  auto* p = static_cast<Problem*>(user);
  try {
    p->TorqueAt(t);
    p->data.SetTime(*p->model, p->t0_s + t);
    return internal::StateDerivative(*p->model, p->data, y, p->tau, p->m_l, p->qdd, ydot, &p->callback_error);
  } catch (...) {
    NoteException(p, "right-hand side");
  }
  return -1;
}

// J_x = dX'/dX = [[0, I], [df/dq, df/dq']], exact.
int Jacobian(sunrealtype t, N_Vector y, N_Vector, SUNMatrix jac, void* user, N_Vector, N_Vector,
             N_Vector) {
  auto* p = static_cast<Problem*>(user);
  try {
    if (!p->DerivativesAt(t, N_VGetArrayPointer(y))) return 1;
    internal::StateJacobian(p->derivatives.d_q, p->derivatives.d_qd, jac);
    return 0;
  } catch (...) {
    NoteException(p, "Jacobian");
  }
  return -1;
}

// All sensitivity right-hand sides at once: s_i' = J_x s_i + J_p e_i, where the first 2n
// sensitivities (initial state) have no parameter term, the next n have [0; df/dtau_k], then
// (linear hold only) n with [0; df/dtau_end_k], and the last [0; df/dm_l]. Under the linear hold
// tau(t) = (1 - t/L) tau + (t/L) tau_end, so df/dtau_k is weighted by 1 - t/L and df/dtau_end_k by t/L.
int SensitivityRhs(int count, sunrealtype t, N_Vector y, N_Vector, N_Vector* yS, N_Vector* ySdot,
                   void* user, N_Vector, N_Vector) {
  auto* p = static_cast<Problem*>(user);
  try {
    const int n = p->n;
    if (!p->DerivativesAt(t, N_VGetArrayPointer(y))) return 1;
    const ForwardDynamicsJacobians& d = p->derivatives;
    const double late = p->linear ? t / p->ramp_s : 0.0, early = 1.0 - late;
    const int tau_end_first = p->linear ? 3 * n : count;  // first tau_end sensitivity, if any
    for (int i = 0; i < count; ++i) {
      Eigen::Map<const VectorXd> s(N_VGetArrayPointer(yS[i]), 2 * n);
      Eigen::Map<VectorXd> ds(N_VGetArrayPointer(ySdot[i]), 2 * n);
      ds.head(n) = s.tail(n);
      ds.tail(n).noalias() = d.d_q * s.head(n);
      ds.tail(n).noalias() += d.d_qd * s.tail(n);
      if (i >= 2 * n && i < 3 * n) ds.tail(n) += early * d.d_tau.col(i - 2 * n);
      if (i >= tau_end_first && i < tau_end_first + n) ds.tail(n) += late * d.d_tau.col(i - tau_end_first);
      if (i == count - 1) ds.tail(n) += d.d_m_l;
    }
    return 0;
  } catch (...) {
    NoteException(p, "sensitivity right-hand side");
  }
  return -1;
}


}  // namespace

bool TransitionOptions::IsValid(std::string* why) const {
  return OptionChecks(why)
      .Positive("rtol", rtol)
      .Positive("atol", atol)
      .AtLeast("max_steps", static_cast<double>(max_steps), 1)
      .Rule(hold == TorqueHold::kZeroOrder || hold == TorqueHold::kLinear, "unknown hold")
      .ok();
}

// Everything SUNDIALS allocates, freed in reverse order.
struct ContinuousTransition::Impl {
  TransitionOptions options;
  Problem problem;
  int sensitivity_count = 0;  // 3n + 1, or 4n + 1 under the linear hold
  SUNContext context = nullptr;
  N_Vector y = nullptr;
  N_Vector* yS = nullptr;
  SUNMatrix matrix = nullptr;
  SUNLinearSolver solver = nullptr;
  void* memory = nullptr;
  bool initialised = false;              // CVodeInit done
  bool sensitivities_initialised = false;  // CVodeSensInit done
  long last_steps = 0;

  Impl(const Model& model, TransitionOptions o)
      : options(o),
        problem(model),
        sensitivity_count((o.linear() ? 4 : 3) * model.dof() + 1) {
    problem.linear = o.linear();
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl() {
    if (memory != nullptr) CVodeFree(&memory);
    if (solver != nullptr) SUNLinSolFree(solver);
    if (matrix != nullptr) SUNMatDestroy(matrix);
    if (yS != nullptr) N_VDestroyVectorArray(yS, sensitivity_count);
    if (y != nullptr) N_VDestroy(y);
    if (context != nullptr) SUNContext_Free(&context);
  }

  std::string Describe(const std::string& what, int flag) const {
    std::string text = what + ": " + internal::CvodesFlagName(flag);
    if (!problem.callback_error.empty()) text += " (" + problem.callback_error + ")";
    if (!problem.cvode_error.empty()) text += " (" + problem.cvode_error + ")";
    return text;
  }

  // Creates the context, vectors, solver and CVODES memory (not yet CVodeInit). Empty on success.
  std::string Create() {
    const int n = problem.n;
    if (SUNContext_Create(nullptr, &context) != 0) return "SUNContext_Create failed";
    y = N_VNew_Serial(2 * n, context);
    if (y == nullptr) return "SUNDIALS could not allocate";
    N_VConst(0.0, y);
    yS = N_VCloneVectorArray(sensitivity_count, y);
    matrix = SUNDenseMatrix(2 * n, 2 * n, context);
    if (yS == nullptr || matrix == nullptr) return "SUNDIALS could not allocate";
    solver = SUNLinSol_Dense(y, matrix, context);
    memory = CVodeCreate(CV_BDF, context);
    if (solver == nullptr || memory == nullptr) return "SUNDIALS could not allocate";
    int flag = CVodeSetErrHandlerFn(memory, internal::CaptureCvodesError<Problem>, &problem);
    if (flag == CV_SUCCESS) flag = CVodeInit(memory, Rhs, 0.0, y);
    if (flag == CV_SUCCESS) flag = CVodeSStolerances(memory, options.rtol, options.atol);
    if (flag == CV_SUCCESS) flag = CVodeSetUserData(memory, &problem);
    if (flag == CV_SUCCESS) flag = CVodeSetLinearSolver(memory, solver, matrix);
    if (flag == CV_SUCCESS) flag = CVodeSetJacFn(memory, Jacobian);
    if (flag == CV_SUCCESS) flag = CVodeSetMaxNumSteps(memory, options.max_steps);
    if (flag != CV_SUCCESS) return Describe("CVODES setup failed", flag);
    initialised = true;
    return {};
  }

  // S(0) = [I, 0]: identity for the 2n initial states, zero for the n + 1 parameters.
  void ResetSensitivities() {
    const int n = problem.n;
    for (int i = 0; i < sensitivity_count; ++i) {
      N_VConst(0.0, yS[i]);
      if (i < 2 * n) N_VGetArrayPointer(yS[i])[i] = 1.0;
    }
  }

  std::string EnableSensitivities() {
    ResetSensitivities();
    int flag = CV_SUCCESS;
    if (!sensitivities_initialised) {
      flag = CVodeSensInit(memory, sensitivity_count, CV_STAGGERED, SensitivityRhs, yS);
      if (flag == CV_SUCCESS) {
        std::vector<double> atol_s(sensitivity_count, options.atol);
        flag = CVodeSensSStolerances(memory, options.rtol, atol_s.data());
      }
      if (flag == CV_SUCCESS) flag = CVodeSetSensErrCon(memory, SUNTRUE);
      if (flag != CV_SUCCESS) return Describe("CVODES sensitivity setup failed", flag);
      sensitivities_initialised = true;
      return {};
    }
    flag = CVodeSensReInit(memory, CV_STAGGERED, yS);
    if (flag != CV_SUCCESS) return Describe("CVodeSensReInit failed", flag);
    return {};
  }
};

ContinuousTransition::ContinuousTransition(const Model& model, TransitionOptions options)
    : impl_(std::make_unique<Impl>(model, options)) {}
ContinuousTransition::~ContinuousTransition() = default;
ContinuousTransition::ContinuousTransition(ContinuousTransition&&) noexcept = default;
ContinuousTransition& ContinuousTransition::operator=(ContinuousTransition&&) noexcept = default;

long ContinuousTransition::last_steps() const { return impl_->last_steps; }

void ContinuousTransition::SetStartTime(double t0_s) {
  impl_->problem.t0_s = t0_s;
  impl_->problem.derivatives_valid = false;
}

bool ContinuousTransition::Step(const VectorXd& x, const VectorXd& tau, double m_l, double h,
                                bool jacobians, Transition* out, std::string* error) {
  if (out == nullptr) {
    if (error != nullptr) *error = "no output Transition given";
    return false;
  }
  std::vector<Transition> through(1);
  std::swap(through[0], *out);  // reuse its storage
  const bool ok = StepThrough(x, tau, m_l, {h}, jacobians, &through, error);
  std::swap(through[0], *out);
  return ok;
}

bool ContinuousTransition::StepThrough(const VectorXd& x, const VectorXd& tau, double m_l,
                                       const std::vector<double>& h, bool jacobians,
                                       std::vector<Transition>* out, std::string* error) {
  return StepThrough(x, tau, tau, h.empty() ? 1.0 : h.back(), m_l, h, jacobians, out, error);
}

bool ContinuousTransition::StepThrough(const VectorXd& x, const VectorXd& tau,
                                       const VectorXd& tau_end, double interval_s, double m_l,
                                       const std::vector<double>& h, bool jacobians,
                                       std::vector<Transition>* out, std::string* error) {
  Impl& s = *impl_;
  Problem& p = s.problem;
  const int n = p.n;
  auto fail = [error](std::string why) {
    if (error != nullptr) *error = std::move(why);
    return false;
  };
  s.last_steps = 0;
  if (std::string why; !s.options.IsValid(&why)) return fail("invalid options: " + why);
  if (out == nullptr) return fail("no output Transition given");
  {
    std::ostringstream text;
    if (x.size() != 2 * n) text << "x must have 2 dof = " << 2 * n << " entries, got " << x.size();
    else if (tau.size() != n) text << "tau must have dof = " << n << " entries, got " << tau.size();
    else if (!x.allFinite()) text << "x is not finite";
    else if (!tau.allFinite()) text << "tau is not finite";
    else if (tau_end.size() != n || !tau_end.allFinite()) text << "tau_end must be " << n << " finite entries";
    else if (!std::isfinite(m_l)) text << "m_l is not finite";
    else if (h.empty()) text << "no time h given";
    for (size_t k = 0; k < h.size() && text.str().empty(); ++k) {
      if (!(h[k] > (k == 0 ? 0.0 : h[k - 1])) || !std::isfinite(h[k])) {
        text << "h must be > 0 and ascending, got h[" << k << "] = " << h[k];
      }
    }
    if (text.str().empty() && (!(interval_s > 0.0) || !std::isfinite(interval_s))) {
      text << "interval_s must be > 0, got " << interval_s;
    }
    if (text.str().empty() && h.back() > interval_s * (1.0 + 1e-12)) text << "h.back() is past interval_s";
    if (!text.str().empty()) return fail(text.str());
  }

  p.callback_error.clear();
  p.cvode_error.clear();
  p.tau = tau;
  p.tau_start = tau;
  p.ramp = (tau_end - tau) / interval_s;
  p.ramp_s = interval_s;
  p.m_l = m_l;
  p.derivatives_valid = false;  // tau and m_l changed

  if (s.memory == nullptr) {
    if (std::string why = s.Create(); !why.empty()) return fail(why);
  }
  Eigen::Map<VectorXd> y(N_VGetArrayPointer(s.y), 2 * n);
  y = x;
  int flag = CVodeReInit(s.memory, 0.0, s.y);
  if (flag != CV_SUCCESS) return fail(s.Describe("CVodeReInit failed", flag));
  if (jacobians) {
    if (std::string why = s.EnableSensitivities(); !why.empty()) return fail(why);
  } else if (s.sensitivities_initialised) {
    flag = CVodeSensToggleOff(s.memory);
    if (flag != CV_SUCCESS) return fail(s.Describe("CVodeSensToggleOff failed", flag));
  }
  flag = CVodeSetStopTime(s.memory, h.back());
  if (flag != CV_SUCCESS) return fail(s.Describe("CVodeSetStopTime failed", flag));

  out->resize(h.size());
  for (size_t k = 0; k < h.size(); ++k) {
    double reached = 0.0;
    flag = CVode(s.memory, h[k], s.y, &reached, CV_NORMAL);
    CVodeGetNumSteps(s.memory, &s.last_steps);
    if (flag < 0) {
      std::ostringstream why;
      why << "CVODES failed at t = " << reached << " s of h = " << h[k] << " s";
      return fail(s.Describe(why.str(), flag));
    }
    Transition& o = (*out)[k];
    o.next = y;
    if (!jacobians) continue;
    flag = CVodeGetSens(s.memory, &reached, s.yS);
    if (flag != CV_SUCCESS) return fail(s.Describe("CVodeGetSens failed", flag));
    o.d_x.resize(2 * n, 2 * n);
    o.d_tau.resize(2 * n, n);
    o.d_tau_end.resize(2 * n, p.linear ? n : 0);
    o.d_m_l.resize(2 * n);
    for (int i = 0; i < s.sensitivity_count; ++i) {
      Eigen::Map<const VectorXd> column(N_VGetArrayPointer(s.yS[i]), 2 * n);
      if (i < 2 * n) {
        o.d_x.col(i) = column;
      } else if (i < 3 * n) {
        o.d_tau.col(i - 2 * n) = column;
      } else if (i + 1 < s.sensitivity_count) {
        o.d_tau_end.col(i - 3 * n) = column;
      } else {
        o.d_m_l = column;
      }
    }
  }
  return true;
}

}  // namespace dlcc::engine
