#include "engine/ilp/discrete_dynamics.h"

#include "engine/dynamics/dynamics.h"

namespace dlcc::engine {

bool DiscreteDynamics::NextThrough(const Eigen::VectorXd& x, const Eigen::VectorXd& tau,
                                   const Eigen::VectorXd& tau_end, double m_l,
                                   double t0_s, const std::vector<double>& p,
                                   std::vector<Eigen::VectorXd>* next, std::string* error) {
  next->resize(p.size());
  for (size_t k = 0; k < p.size(); ++k) {
    if (!Next(x, tau, tau_end, m_l, t0_s, p[k], &(*next)[k], error)) return false;
  }
  return true;
}

bool DiscreteDynamics::LinearizeThrough(const Eigen::VectorXd& x, const Eigen::VectorXd& tau,
                                        const Eigen::VectorXd& tau_end, double m_l,
                                        double t0_s, const std::vector<double>& p,
                                        std::vector<LinearTransition>* out, std::string* error) {
  out->resize(p.size());
  for (size_t k = 0; k < p.size(); ++k) {
    if (!Linearize(x, tau, tau_end, m_l, t0_s, p[k], &(*out)[k], error)) return false;
  }
  return true;
}

namespace {

// Explicit Euler: q(j+1) = q + p q', q'(j+1) = q' + p f(q, q', tau, m_l).
class EulerDynamics : public DiscreteDynamics {
 public:
  explicit EulerDynamics(const Model& model)
      : model_(model), data_(model), f_(model.dof()), jacobians_(model.dof()) {}

  bool Next(const Eigen::VectorXd& x, const Eigen::VectorXd& tau, const Eigen::VectorXd& /*tau_end*/,
            double m_l, double t0_s, double p, Eigen::VectorXd* next, std::string* /*error*/) override {
    const int n = model_.dof();
    data_.SetTime(model_, t0_s);
    ForwardDynamics(model_, data_, x.head(n), x.tail(n), tau, m_l, f_);
    next->resize(2 * n);
    next->head(n) = x.head(n) + p * x.tail(n);
    next->tail(n) = x.tail(n) + p * f_;
    return true;
  }

  bool Linearize(const Eigen::VectorXd& x, const Eigen::VectorXd& tau,
                 const Eigen::VectorXd& /*tau_end*/, double m_l, double t0_s, double p, LinearTransition* out,
                 std::string* /*error*/) override {
    const int n = model_.dof();
    data_.SetTime(model_, t0_s);
    ForwardDynamicsDerivatives(model_, data_, x.head(n), x.tail(n), tau, m_l, &jacobians_);
    const ForwardDynamicsJacobians& f = jacobians_;
    out->next.resize(2 * n);
    out->next.head(n) = x.head(n) + p * x.tail(n);
    out->next.tail(n) = x.tail(n) + p * f.qdd;
    out->A.setZero(2 * n, 2 * n);
    out->A.topLeftCorner(n, n).setIdentity();
    out->A.topRightCorner(n, n) = p * Eigen::MatrixXd::Identity(n, n);
    out->A.bottomLeftCorner(n, n) = p * f.d_q;
    out->A.bottomRightCorner(n, n) = Eigen::MatrixXd::Identity(n, n) + p * f.d_qd;
    out->B.setZero(2 * n, n);
    out->B.bottomRows(n) = p * f.d_tau;
    out->B_end.resize(2 * n, 0);
    out->c.setZero(2 * n);
    out->c.tail(n) = p * f.d_m_l;
    return true;
  }

 private:
  const Model& model_;
  DynamicsData data_;
  Eigen::VectorXd f_;
  ForwardDynamicsJacobians jacobians_;
};

// The continuous robot over the interval under the held torque (CVODES, forward sensitivities).
class ContinuousDynamics : public DiscreteDynamics {
 public:
  ContinuousDynamics(const Model& model, const TransitionOptions& options)
      : transition_(model, options) {}

  bool Next(const Eigen::VectorXd& x, const Eigen::VectorXd& tau, const Eigen::VectorXd& tau_end,
            double m_l, double t0_s, double p, Eigen::VectorXd* next, std::string* error) override {
    transition_.SetStartTime(t0_s);
    if (!transition_.StepThrough(x, tau, tau_end, p, m_l, {p}, false, &through_, error)) return false;
    *next = through_[0].next;
    return true;
  }

  bool Linearize(const Eigen::VectorXd& x, const Eigen::VectorXd& tau,
                 const Eigen::VectorXd& tau_end, double m_l, double t0_s, double p, LinearTransition* out,
                 std::string* error) override {
    transition_.SetStartTime(t0_s);
    if (!transition_.StepThrough(x, tau, tau_end, p, m_l, {p}, true, &through_, error)) return false;
    Copy(through_[0], out);
    return true;
  }

  bool NextThrough(const Eigen::VectorXd& x, const Eigen::VectorXd& tau,
                   const Eigen::VectorXd& tau_end, double m_l, double t0_s, const std::vector<double>& p,
                   std::vector<Eigen::VectorXd>* next, std::string* error) override {
    if (p.empty()) return NoTimes(error);
    transition_.SetStartTime(t0_s);
    if (!transition_.StepThrough(x, tau, tau_end, p.back(), m_l, p, false, &through_, error)) {
      return false;
    }
    next->resize(p.size());
    for (size_t k = 0; k < p.size(); ++k) (*next)[k] = through_[k].next;
    return true;
  }

  bool LinearizeThrough(const Eigen::VectorXd& x, const Eigen::VectorXd& tau,
                        const Eigen::VectorXd& tau_end, double m_l, double t0_s, const std::vector<double>& p,
                        std::vector<LinearTransition>* out, std::string* error) override {
    if (p.empty()) return NoTimes(error);
    transition_.SetStartTime(t0_s);
    if (!transition_.StepThrough(x, tau, tau_end, p.back(), m_l, p, true, &through_, error)) {
      return false;
    }
    out->resize(p.size());
    for (size_t k = 0; k < p.size(); ++k) Copy(through_[k], &(*out)[k]);
    return true;
  }

 private:
  static bool NoTimes(std::string* error) {
    if (error != nullptr) *error = "no time given";
    return false;
  }
  static void Copy(const Transition& from, LinearTransition* to) {
    to->next = from.next;
    to->A = from.d_x;
    to->B = from.d_tau;
    to->B_end = from.d_tau_end;
    to->c = from.d_m_l;
  }

  ContinuousTransition transition_;
  std::vector<Transition> through_;
};

}  // namespace

std::unique_ptr<DiscreteDynamics> MakeContinuousDynamics(const Model& model,
                                                         const TransitionOptions& options) {
  return std::make_unique<ContinuousDynamics>(model, options);
}

std::unique_ptr<DiscreteDynamics> MakeEulerDynamics(const Model& model) {
  return std::make_unique<EulerDynamics>(model);
}

}  // namespace dlcc::engine
