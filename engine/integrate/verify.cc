#include "engine/integrate/internal/cvodes_support.h"
#include "engine/integrate/verify.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <limits>
#include <sstream>

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "engine/dynamics/dynamics.h"
#include "engine/problem/rows.h"
#include "engine/util/option_checks.h"

namespace dlcc::engine {
namespace {

using Eigen::VectorXd;

// The piecewise torque profile tau(t) and its slope, on interval j of the trajectory.
class TorqueProfile {
 public:
  TorqueProfile(const DiscreteTrajectory& trajectory, TorqueHold hold)
      : trajectory_(trajectory), hold_(hold), m_(trajectory.intervals()) {}

  // Node time t_j, j in [0, m]; the last node is exactly T.
  double Node(int j) const {
    return j == m_ ? trajectory_.duration_s : trajectory_.duration_s * j / m_;
  }

  // tau(t) and tau'(t) on interval j (t in [t_j, t_j+1]), dof entries each; no allocation.
  void At(int j, double t, VectorXd* tau, VectorXd* tau_dot) const {
    if (hold_ == TorqueHold::kZeroOrder || j + 1 >= m_) {
      *tau = trajectory_.tau[j];
      tau_dot->setZero();
      return;
    }
    const double length = Node(j + 1) - Node(j);
    const double s = (t - Node(j)) / length;
    *tau_dot = (trajectory_.tau[j + 1] - trajectory_.tau[j]) / length;
    *tau = trajectory_.tau[j] + s * (trajectory_.tau[j + 1] - trajectory_.tau[j]);
  }

 private:
  const DiscreteTrajectory& trajectory_;
  TorqueHold hold_;
  int m_;
};

// What the CVODES callbacks see: the dynamics workspace, the current interval, and the last error
// an exception or CVODES itself reported (exceptions never cross the C callbacks).
struct Problem {
  const Model* model = nullptr;
  const TorqueProfile* profile = nullptr;
  double m_l = 0.0;
  int interval = 0;
  DynamicsData data;
  ForwardDynamicsJacobians jacobians;
  VectorXd tau, tau_dot, qdd;
  std::string callback_error;  // from an exception in a callback
  std::string cvode_error;     // the last message CVODES reported

  explicit Problem(const Model& m)
      : model(&m), data(m), jacobians(m.dof()), tau(m.dof()), tau_dot(m.dof()), qdd(m.dof()) {}
};

// X' = [q'; f(q, q', tau(t), m_l)]. Returns 1 (recoverable: CVODES retries with a smaller step)
// when f is not finite, -1 after an exception.
int Rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
  auto* p = static_cast<Problem*>(user);
  try {
    p->profile->At(p->interval, t, &p->tau, &p->tau_dot);
    p->data.SetTime(*p->model, t);
    return internal::StateDerivative(*p->model, p->data, y, p->tau, p->m_l, p->qdd, ydot, &p->callback_error);
  } catch (...) {
    internal::NoteCallbackException("right-hand side", &p->callback_error);
  }
  return -1;
}

// dX'/dX = [[0, I], [df/dq, df/dq']], exact (tau depends on t only).
int Jacobian(sunrealtype t, N_Vector y, N_Vector, SUNMatrix jac, void* user, N_Vector, N_Vector,
             N_Vector) {
  auto* p = static_cast<Problem*>(user);
  try {
    const int n = p->model->dof();
    Eigen::Map<const VectorXd> x(N_VGetArrayPointer(y), 2 * n);
    p->profile->At(p->interval, t, &p->tau, &p->tau_dot);
    p->data.SetTime(*p->model, t);
    ForwardDynamicsDerivatives(*p->model, p->data, x.head(n), x.tail(n), p->tau, p->m_l,
                               &p->jacobians);
    if (!p->jacobians.d_q.allFinite() || !p->jacobians.d_qd.allFinite()) return 1;
    internal::StateJacobian(p->jacobians.d_q, p->jacobians.d_qd, jac);
    return 0;
  } catch (...) {
    internal::NoteCallbackException("Jacobian", &p->callback_error);
  }
  return -1;
}


// Everything SUNDIALS allocates for one call, freed in reverse order.
struct Cvodes {
  SUNContext context = nullptr;
  N_Vector y = nullptr;
  SUNMatrix matrix = nullptr;
  SUNLinearSolver solver = nullptr;
  void* memory = nullptr;
  Cvodes() = default;
  Cvodes(const Cvodes&) = delete;
  Cvodes& operator=(const Cvodes&) = delete;
  ~Cvodes() {
    if (memory != nullptr) CVodeFree(&memory);
    if (solver != nullptr) SUNLinSolFree(solver);
    if (matrix != nullptr) SUNMatDestroy(matrix);
    if (y != nullptr) N_VDestroy(y);
    if (context != nullptr) SUNContext_Free(&context);
  }
};

constexpr int kKinds = 4;  // ConstraintKind's values, 0..3, in the order of VerifyResult::worst
int Index(ConstraintKind kind) { return static_cast<int>(kind); }

// The natural size of a violation (rows.h), to compare kinds in different units.
double Scale(const PointRows& rows, const Violation& v) {
  const std::optional<ConstraintKind> kind = ConstraintOf(v.kind);
  return kind ? rows.Size(*kind, v.joint) : 1.0;
}

// Evaluates the constraints (rows.h PointRows) at one point of the continuous solution and keeps
// the worst per kind.
class Checker {
 public:
  // smooth_jerk: q''' is a function inside the intervals (the linear hold), so its pointwise
  // violations there count among the interior violations too.
  Checker(const Model& model, const ConstraintSet& constraints, double m_l, bool smooth_jerk)
      : smooth_jerk_(smooth_jerk),
        model_(model),
        constraints_(constraints),
        m_l_(m_l),
        data_(model),
        rows_(model, constraints, data_),
        kinds_(rows_.Stated(smooth_jerk)),
        jacobians_(model.dof()),
        qdd_(model.dof()),
        jerk_(model.dof()) {
    applies_[Index(ConstraintKind::kTorqueSpeed)] = constraints.torque_speed;
    if (constraints.joint_limits) {
      for (int i = 0; i < model.dof(); ++i) {
        bool& limits = applies_[Index(ConstraintKind::kJointLimits)];
        limits = limits || std::isfinite(model.q_lower_rad[i]) || std::isfinite(model.q_upper_rad[i]);
      }
    }
    applies_[Index(ConstraintKind::kZmp)] = constraints.zmp;
    applies_[Index(ConstraintKind::kJerk)] = constraints.jerk_max_rad_s3.has_value();
    for (int k = 0; k < kKinds; ++k) {
      worst_[k].value = -std::numeric_limits<double>::infinity();
      worst_[k].kind = Of(static_cast<ConstraintKind>(k));
    }
  }

  // The state (q, q') at time t, driven by tau with slope tau_dot. Leaves q'' in qdd(). AtInside:
  // t lies strictly inside interval `interval` (from t0, p long); its worst violation is kept.
  void At(double t, const Eigen::Ref<const VectorXd>& q, const Eigen::Ref<const VectorXd>& qd,
          const VectorXd& tau, const VectorXd& tau_dot) {
    inside_ = nullptr;
    Evaluate(t, q, qd, tau, tau_dot);
  }
  void AtInside(double t, const Eigen::Ref<const VectorXd>& q, const Eigen::Ref<const VectorXd>& qd,
                const VectorXd& tau, const VectorXd& tau_dot, int interval, double t0, double p) {
    InteriorViolation here;
    here.interval = interval;
    here.scaled = 0.0;  // only violations count
    inside_ = &here;
    Evaluate(t, q, qd, tau, tau_dot);
    inside_ = nullptr;
    if (here.scaled <= 0.0) return;
    here.fraction = (t - t0) / p;
    if (!interior_.empty() && interior_.back().interval == interval) {
      if (here.scaled > interior_.back().scaled) interior_.back() = here;
    } else {
      interior_.push_back(here);
    }
  }

  const std::vector<InteriorViolation>& interior_violations() const { return interior_; }

  // The change of q'' across one interval of length p, node to node: the ILP's jerk row.
  void IntervalJerk(double t, const VectorXd& qdd_begin, const VectorXd& qdd_end, double p) {
    if (!applies_[Index(ConstraintKind::kJerk)]) return;
    for (int i = 0; i < model_.dof(); ++i) {
      const double jerk = JerkRows::IntervalMean(qdd_begin[i], qdd_end[i], p);
      const double limit = (*constraints_.jerk_max_rad_s3)[i];
      Note(ConstraintKind::kJerk, i, jerk >= 0.0 ? Side::kUpper : Side::kLower, JerkRows::Excess(jerk, limit),
           jerk >= 0.0 ? limit : -limit, t);
    }
  }

  const VectorXd& qdd() const { return qdd_; }
  const PointRows& rows() const { return rows_; }

  std::vector<Violation> Worst() const {
    std::vector<Violation> worst;
    for (int k = 0; k < kKinds; ++k) {
      if (applies_[k] && worst_[k].value != -std::numeric_limits<double>::infinity()) {
        worst.push_back(worst_[k]);
      }
    }
    return worst;
  }

 private:
  void Evaluate(double t, const Eigen::Ref<const VectorXd>& q, const Eigen::Ref<const VectorXd>& qd,
                const VectorXd& tau, const VectorXd& tau_dot) {
    data_.SetTime(model_, t);
    if (applies_[Index(ConstraintKind::kJerk)]) {
      ForwardDynamicsDerivatives(model_, data_, q, qd, tau, m_l_, &jacobians_);
      qdd_ = jacobians_.qdd;
      jerk_ = JerkRows::Smooth(jacobians_, qd, tau_dot);
    } else {
      ForwardDynamics(model_, data_, q, qd, tau, m_l_, qdd_);
    }
    // kinds_ holds the pointwise jerk only where it is a function (the linear hold; verify.h).
    rows_.Evaluate(kinds_, data_, q, qd, tau, m_l_, qdd_, &jerk_,
                   [&](ConstraintKind kind, int joint, Side side, double excess, double limit) {
                     Note(kind, joint, side, excess, limit, t);
                   });
  }

  void Note(ConstraintKind kind, int joint, Side side, double value, double limit, double t) {
    Violation& w = worst_[Index(kind)];
    if (value > w.value || std::isnan(value)) {
      if (std::isnan(w.value)) return;  // the first NaN stays: it is the one to report
      w.value = value;
      w.joint = joint;
      w.time_s = t;
      w.side = Of(side);
      w.limit = limit;
    }
    if (inside_ != nullptr && (kind != ConstraintKind::kJerk || smooth_jerk_)) {
      const double scaled = value / rows_.Size(kind, joint);
      if (scaled > inside_->scaled) {
        inside_->scaled = scaled;
        Violation& v = inside_->violation;
        v.value = value;
        v.kind = Of(kind);
        v.joint = joint;
        v.time_s = t;
        v.side = Of(side);
        v.limit = limit;
      }
    }
  }

  bool smooth_jerk_;
  const Model& model_;
  const ConstraintSet& constraints_;
  double m_l_;
  DynamicsData data_;
  PointRows rows_;
  PointRows::Kinds kinds_;
  ForwardDynamicsJacobians jacobians_;
  VectorXd qdd_, jerk_;
  std::array<bool, kKinds> applies_{};
  std::array<Violation, kKinds> worst_;
  InteriorViolation* inside_ = nullptr;  // the check point being evaluated, when inside
  std::vector<InteriorViolation> interior_;
};

// Why the inputs cannot be verified, or empty.
std::string CheckInputs(const Model& model, const ConstraintSet& constraints,
                        const DiscreteTrajectory& t, const VerifyOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) return "invalid options: " + why;
  const int n = model.dof(), m = t.intervals();
  std::ostringstream text;
  if (m < 1) return "the trajectory has no interval";
  if (static_cast<int>(t.q.size()) != m + 1 || static_cast<int>(t.qd.size()) != m + 1) {
    text << "the trajectory must have m + 1 = " << m + 1 << " nodes, got " << t.q.size()
         << " q and " << t.qd.size() << " q'";
    return text.str();
  }
  for (int j = 0; j <= m; ++j) {
    if (t.q[j].size() != n || t.qd[j].size() != n || (j < m && t.tau[j].size() != n)) {
      text << "node " << j << " does not have " << n << " entries per vector";
      return text.str();
    }
    if (j < m && !t.tau[j].allFinite()) {
      text << "the torque of interval " << j << " is not finite";
      return text.str();
    }
  }
  if (!t.q[0].allFinite() || !t.qd[0].allFinite()) return "the first node is not finite";
  if (!(t.duration_s > 0.0) || !std::isfinite(t.duration_s)) {
    text << "duration_s must be > 0, got " << t.duration_s;
    return text.str();
  }
  if (!std::isfinite(t.m_l)) return "the payload m_l is not finite";
  if (constraints.zmp && !model.support) return "the ZMP constraint needs a model with a support";
  if (constraints.jerk_max_rad_s3 && constraints.jerk_max_rad_s3->size() != n) {
    text << "jerk_max_rad_s3 must have " << n << " entries, got "
         << constraints.jerk_max_rad_s3->size();
    return text.str();
  }
  return {};
}

}  // namespace

const char* ToString(VerifyStatus status) {
  switch (status) {
    case VerifyStatus::kVerified:
      return "verified";
    case VerifyStatus::kNotVerified:
      return "not_verified";
    case VerifyStatus::kIntegrationFailed:
      return "integration_failed";
  }
  return "?";
}

std::string DescribeViolation(const Model& model, const Violation& v) {
  std::ostringstream text;
  text.precision(4);
  const std::string joint = v.joint >= 0 && v.joint < model.dof() ? " " + model.active_joint_names[v.joint] : "";
  if (v.kind == ViolationKind::kFinalState) {
    text << "the end state misses the target" << joint << " " << ToString(v.side) << " by " << std::abs(v.value)
         << (v.side == ViolationSide::kVelocity ? " rad/s" : " rad");
    return text.str();
  }
  const char* unit = v.kind == ViolationKind::kTorqueSpeed   ? " N m"
                     : v.kind == ViolationKind::kJointLimits ? " rad"
                     : v.kind == ViolationKind::kZmp         ? " m"
                                                             : " rad/s^3";
  text << ToString(v.kind) << " " << ToString(v.side) << joint << " at t = " << v.time_s << " s "
       << (v.value > 0.0 ? "exceeds its limit by " : "is within its limit by ") << std::abs(v.value)
       << unit;
  if (v.limit != 0.0) text << " (bound " << v.limit << unit << ")";
  return text.str();
}

bool VerifyOptions::IsValid(std::string* why) const {
  return OptionChecks(why)
      .Positive("rtol", rtol)
      .Positive("atol", atol)
      .AtLeast("checks_per_interval", checks_per_interval, 0)
      .AtLeast("max_steps_per_interval", static_cast<double>(max_steps_per_interval), 1)
      .Positive("tolerance", tolerance)
      .Rule(hold == TorqueHold::kZeroOrder || hold == TorqueHold::kLinear, "unknown hold")
      .Rule(method == IntegratorMethod::kBdf || method == IntegratorMethod::kAdams, "unknown method")
      .ok();
}

VerifyResult VerifyTrajectory(const Model& model, const ConstraintSet& constraints,
                              const DiscreteTrajectory& trajectory, const VerifyOptions& options) {
  const auto begin = std::chrono::steady_clock::now();
  VerifyResult result;
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  };
  result.message = CheckInputs(model, constraints, trajectory, options);
  if (!result.message.empty()) {
    result.time_s = elapsed();
    return result;
  }
  const int n = model.dof(), m = trajectory.intervals();
  const TorqueProfile profile(trajectory, options.hold);
  Problem problem(model);
  problem.profile = &profile;
  problem.m_l = trajectory.m_l;
  Checker checker(model, constraints, trajectory.m_l, options.hold == TorqueHold::kLinear);

  Cvodes cv;
  auto fail = [&](const std::string& what) {
    result.status = VerifyStatus::kIntegrationFailed;
    result.message = what;
    result.worst = checker.Worst();
    result.time_s = elapsed();
    return result;
  };
  if (SUNContext_Create(nullptr, &cv.context) != 0) return fail("SUNContext_Create failed");
  cv.y = N_VNew_Serial(2 * n, cv.context);
  cv.matrix = SUNDenseMatrix(2 * n, 2 * n, cv.context);
  if (cv.y == nullptr || cv.matrix == nullptr) return fail("SUNDIALS could not allocate");
  cv.solver = SUNLinSol_Dense(cv.y, cv.matrix, cv.context);
  cv.memory = CVodeCreate(options.method == IntegratorMethod::kBdf ? CV_BDF : CV_ADAMS, cv.context);
  if (cv.solver == nullptr || cv.memory == nullptr) return fail("SUNDIALS could not allocate");
  Eigen::Map<VectorXd> x(N_VGetArrayPointer(cv.y), 2 * n);
  x.head(n) = trajectory.q[0];
  x.tail(n) = trajectory.qd[0];

  auto setup = [&]() -> std::string {
    int flag = CVodeSetErrHandlerFn(cv.memory, internal::CaptureCvodesError<Problem>, &problem);
    if (flag == CV_SUCCESS) flag = CVodeInit(cv.memory, Rhs, profile.Node(0), cv.y);
    if (flag == CV_SUCCESS) flag = CVodeSStolerances(cv.memory, options.rtol, options.atol);
    if (flag == CV_SUCCESS) flag = CVodeSetUserData(cv.memory, &problem);
    if (flag == CV_SUCCESS) flag = CVodeSetLinearSolver(cv.memory, cv.solver, cv.matrix);
    if (flag == CV_SUCCESS) flag = CVodeSetJacFn(cv.memory, Jacobian);
    if (flag == CV_SUCCESS) flag = CVodeSetMaxNumSteps(cv.memory, options.max_steps_per_interval);
    if (flag == CV_SUCCESS) return {};
    return "CVODES setup failed: " + internal::CvodesFlagName(flag) + " " + problem.cvode_error;
  };
  if (const std::string why = setup(); !why.empty()) return fail(why);

  // CVODES' counters restart at every CVodeReInit, so they are summed per interval.
  auto add_statistics = [&] {
    long steps = 0, rhs = 0, lin_rhs = 0, jacobians = 0, error_tests = 0;
    CVodeGetNumSteps(cv.memory, &steps);
    CVodeGetNumRhsEvals(cv.memory, &rhs);
    CVodeGetNumLinRhsEvals(cv.memory, &lin_rhs);
    CVodeGetNumJacEvals(cv.memory, &jacobians);
    CVodeGetNumErrTestFails(cv.memory, &error_tests);
    result.steps += steps;
    result.rhs_evaluations += rhs + lin_rhs;
    result.jacobian_evaluations += jacobians;
    result.error_test_failures += error_tests;
  };
  auto record = [&](double t) {
    result.t_s.push_back(t);
    result.q.push_back(x.head(n));
    result.qd.push_back(x.tail(n));
  };

  VectorXd tau(n), tau_dot(n), qdd_begin(n);  // q'' at the previous node, from the right
  const int checks = options.checks_per_interval;
  for (int j = 0; j < m; ++j) {
    const double t0 = profile.Node(j), t1 = profile.Node(j + 1);
    problem.interval = j;
    if (j > 0 && CVodeReInit(cv.memory, t0, cv.y) != CV_SUCCESS) {
      return fail("CVodeReInit failed at node " + std::to_string(j) + ": " + problem.cvode_error);
    }
    if (CVodeSetStopTime(cv.memory, t1) != CV_SUCCESS) {
      return fail("CVodeSetStopTime failed: " + problem.cvode_error);
    }
    // The node from the right: this interval's torque.
    record(t0);
    profile.At(j, t0, &tau, &tau_dot);
    checker.At(t0, x.head(n), x.tail(n), tau, tau_dot);
    if (j > 0) {
      const double previous = profile.Node(j - 1);
      checker.IntervalJerk(0.5 * (previous + t0), qdd_begin, checker.qdd(), t0 - previous);
    }
    qdd_begin = checker.qdd();
    for (int k = 1; k <= checks + 1; ++k) {
      const double tout = k == checks + 1 ? t1 : t0 + (t1 - t0) * k / (checks + 1);
      double reached = t0;
      const int flag = CVode(cv.memory, tout, cv.y, &reached, CV_NORMAL);
      if (flag < 0) {
        add_statistics();
        std::ostringstream why;
        why << "CVODES failed in interval " << j << " at t = " << reached << " s: "
            << internal::CvodesFlagName(flag);
        if (!problem.callback_error.empty()) why << " (" << problem.callback_error << ")";
        if (!problem.cvode_error.empty()) why << " (" << problem.cvode_error << ")";
        return fail(why.str());
      }
      profile.At(j, tout, &tau, &tau_dot);
      if (k <= checks) {
        record(tout);
        checker.AtInside(tout, x.head(n), x.tail(n), tau, tau_dot, j, t0, t1 - t0);
      } else {
        // The next node from the left, still this interval's torque.
        checker.At(tout, x.head(n), x.tail(n), tau, tau_dot);
      }
    }
    add_statistics();
    if (j + 1 == m) checker.IntervalJerk(0.5 * (t0 + t1), qdd_begin, checker.qdd(), t1 - t0);
  }
  record(profile.Node(m));

  result.status = VerifyStatus::kNotVerified;  // integrated; the verdict below
  result.final_q_error_rad = x.head(n) - trajectory.q[m];
  result.final_qd_error_rad_s = x.tail(n) - trajectory.qd[m];
  result.final_state_error = std::max(result.final_q_error_rad.cwiseAbs().maxCoeff(),
                                      result.final_qd_error_rad_s.cwiseAbs().maxCoeff());
  result.worst = checker.Worst();
  result.interior_violations = checker.interior_violations();
  double largest = -std::numeric_limits<double>::infinity();
  for (const Violation& v : result.worst) {
    const double scaled = v.value / Scale(checker.rows(), v);
    if (result.max_violation.empty() || scaled > largest) {
      result.max_violation = v;
      largest = scaled;
    }
  }
  if (!result.max_violation.empty()) result.max_scaled_violation = largest;
  // The verdict: every kind within the tolerance of its natural size, and the end state met.
  std::vector<std::pair<double, Violation>> failing;
  for (const Violation& v : result.worst) {
    const double scaled = v.value / Scale(checker.rows(), v);
    if (!(scaled <= options.tolerance)) failing.push_back({scaled, v});
  }
  for (int i = 0; i < n; ++i) {
    for (const bool speed : {false, true}) {
      const double error = speed ? result.final_qd_error_rad_s[i] : result.final_q_error_rad[i];
      if (std::abs(error) <= options.tolerance) continue;
      Violation v;
      v.kind = ViolationKind::kFinalState;
      v.joint = i;
      v.time_s = trajectory.duration_s;
      v.side = speed ? ViolationSide::kVelocity : ViolationSide::kPosition;
      v.value = error;
      v.limit = 0.0;
      failing.push_back({std::abs(error), v});
    }
  }
  std::stable_sort(failing.begin(), failing.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  for (auto& [scaled, v] : failing) result.failures.push_back(std::move(v));
  result.status = result.failures.empty() ? VerifyStatus::kVerified : VerifyStatus::kNotVerified;
  std::ostringstream text;
  text.precision(4);
  text << (result.verified() ? "Verified" : "Not verified") << ": integrated " << m << " intervals ("
       << (options.hold == TorqueHold::kZeroOrder ? "zero-order" : "linear") << " hold, "
       << (options.method == IntegratorMethod::kBdf ? "BDF" : "Adams") << ", " << result.steps
       << " steps); the end state misses the last node by " << result.final_state_error;
  if (result.verified()) {
    text << " and every constraint holds within " << options.tolerance << " of its natural size.";
  } else {
    text << ". " << DescribeViolation(model, result.failures.front()) << ".";
    if (result.failures.size() > 1) text << " " << result.failures.size() - 1 << " more failing.";
  }
  if (result.verified() && !result.max_violation.empty()) {
    text << " Closest to its limit: " << DescribeViolation(model, result.max_violation) << ".";
  }
  result.message = text.str();
  result.time_s = elapsed();
  return result;
}

}  // namespace dlcc::engine
