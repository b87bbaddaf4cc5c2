// Instantiates the Newton-Euler recursions for double and for ceres::Jet (exact derivatives).
// This is one of the two heavy translation units of the engine; keep Jet code here.
#include "engine/dynamics/dynamics.h"

#include <algorithm>

#include <Eigen/Cholesky>
#include <ceres/jet.h>

#include "engine/dynamics/internal/recursion.h"
#include "engine/util/demand.h"

namespace dlcc::engine {
namespace internal {

// Forward-mode AD in chunks: the 3 dof + 1 inputs of f are seeded kChunk at a time.
constexpr int kChunk = 8;
using Jet = ceres::Jet<double, kChunk>;

template <typename T>
struct ScalarWorkspace {
  Recursion<T> recursion;
  Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> M;
  Eigen::Matrix<T, Eigen::Dynamic, 1> q, qd, qdd, tau, bias, column, unit, zero;
  Eigen::LLT<Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>> llt;
  explicit ScalarWorkspace(const Model& model)
      : recursion(model),
        M(model.dof(), model.dof()),
        q(model.dof()),
        qd(model.dof()),
        qdd(model.dof()),
        tau(model.dof()),
        bias(model.dof()),
        column(model.dof()),
        unit(model.dof()),
        zero(Eigen::Matrix<T, Eigen::Dynamic, 1>::Zero(model.dof())),
        llt(model.dof()) {}
};

struct DynamicsWorkspaces {
  ScalarWorkspace<double> real;
  ScalarWorkspace<Jet> jet;
  Eigen::MatrixXd inverse_dynamics_jacobian;  // dof x (2 dof + 1): d tau / d(q, q', m_l)
  explicit DynamicsWorkspaces(const Model& model)
      : real(model), jet(model), inverse_dynamics_jacobian(model.dof(), 2 * model.dof() + 1) {}
};

namespace {

// M(q) by dof passes of Newton-Euler with q' = 0, no gravity, q'' = unit vectors.
// Requires Positions() to have run for q.
template <typename T>
void MassMatrixFromPositions(const Model& model, const T& m_l, ScalarWorkspace<T>& ws) {
  const int n = model.dof();
  for (int j = 0; j < n; ++j) {
    ws.unit.setZero();
    ws.unit[j] = T(1.0);
    Motion(model, ws.zero.data(), ws.unit.data(), false, /*driven=*/false, ws.recursion);
    Forces(model, m_l, true, ws.recursion, ws.column.data());
    ws.M.col(j) = ws.column;
  }
  // Symmetrise the round-off.
  ws.M = (0.5 * (ws.M + ws.M.transpose())).eval();
}

// f(q, q', tau, m_l) with all inputs already in ws.q, ws.qd, ws.tau; result in ws.qdd.
template <typename T>
void ForwardDynamicsInWorkspace(const Model& model, const T& m_l, ScalarWorkspace<T>& ws) {
  Positions(model, ws.q.data(), ws.recursion);
  Motion(model, ws.qd.data(), static_cast<const T*>(nullptr), true, /*driven=*/true, ws.recursion);
  Forces(model, m_l, true, ws.recursion, ws.bias.data());
  MassMatrixFromPositions(model, m_l, ws);
  ws.llt.compute(ws.M);
  ws.qdd = ws.llt.solve(ws.tau - ws.bias);
}

}  // namespace
}  // namespace internal

using internal::Jet;
using internal::kChunk;

DynamicsData::DynamicsData(const Model& model)
    : impl_(std::make_unique<internal::DynamicsWorkspaces>(model)) {
  SetTime(model, 0.0);
}

void DynamicsData::SetTime(const Model& model, double t_s) {
  time_s_ = t_s;
  auto& real = impl_->real.recursion;
  auto& jet = impl_->jet.recursion;
  DLCC_DEMAND(real.driven_q.size() == model.driven.size());
  for (size_t k = 0; k < model.driven.size(); ++k) {
    const DrivenState s = model.driven[k].motion.At(t_s);
    real.driven_q[k] = jet.driven_q[k] = s.q;
    real.driven_qd[k] = jet.driven_qd[k] = s.qd;
    real.driven_qdd[k] = jet.driven_qdd[k] = s.qdd;
  }
  // Where the base is (a right stance moves it): computed on the real workspace, copied to the Jets'.
  if (model.support && model.support->LiftsRoot()) {
    internal::BaseMotion(model, t_s, real);
    jet.base_R = real.base_R;
    jet.base_p = real.base_p;
    jet.base_w = real.base_w;
    jet.base_v = real.base_v;
    jet.base_wd = real.base_wd;
    jet.base_a = real.base_a;
  }
}
DynamicsData::~DynamicsData() = default;
DynamicsData::DynamicsData(DynamicsData&&) noexcept = default;
DynamicsData& DynamicsData::operator=(DynamicsData&&) noexcept = default;

ForwardDynamicsJacobians::ForwardDynamicsJacobians(int dof)
    : qdd(dof), d_q(dof, dof), d_qd(dof, dof), d_tau(dof, dof), d_m_l(dof) {}

ToolKinematics::ToolKinematics(int dof) : jacobian(3, dof), angular_jacobian(3, dof) {}

void InverseDynamics(const Model& model, DynamicsData& data, const Ref<const VectorXd>& q,
                     const Ref<const VectorXd>& qd, const Ref<const VectorXd>& qdd, double m_l,
                     Ref<VectorXd> tau) {
  auto& r = data.workspaces().real.recursion;
  internal::Positions(model, q.data(), r);
  internal::Motion(model, qd.data(), qdd.data(), true, /*driven=*/true, r);
  internal::Forces(model, m_l, true, r, tau.data());
}

void InverseDynamicsSplit(const Model& model, DynamicsData& data, const Ref<const VectorXd>& q,
                          const Ref<const VectorXd>& qd, const Ref<const VectorXd>& qdd,
                          Ref<VectorXd> tau_0, Ref<VectorXd> tau_p) {
  auto& r = data.workspaces().real.recursion;
  internal::Positions(model, q.data(), r);
  internal::Motion(model, qd.data(), qdd.data(), true, /*driven=*/true, r);
  internal::Forces(model, 0.0, true, r, tau_0.data());
  internal::Forces(model, 1.0, false, r, tau_p.data());
}

void MassMatrix(const Model& model, DynamicsData& data, const Ref<const VectorXd>& q, double m_l,
                Ref<MatrixXd> M) {
  auto& ws = data.workspaces().real;
  internal::Positions(model, q.data(), ws.recursion);
  internal::MassMatrixFromPositions(model, m_l, ws);
  M = ws.M;
}

void ForwardDynamics(const Model& model, DynamicsData& data, const Ref<const VectorXd>& q,
                     const Ref<const VectorXd>& qd, const Ref<const VectorXd>& tau, double m_l,
                     Ref<VectorXd> qdd) {
  auto& ws = data.workspaces().real;
  ws.q = q;
  ws.qd = qd;
  ws.tau = tau;
  internal::ForwardDynamicsInWorkspace(model, m_l, ws);
  qdd = ws.qdd;
}

void ForwardDynamicsDerivatives(const Model& model, DynamicsData& data,
                                const Ref<const VectorXd>& q, const Ref<const VectorXd>& qd,
                                const Ref<const VectorXd>& tau, double m_l,
                                ForwardDynamicsJacobians* out) {
  DLCC_DEMAND(out != nullptr);
  const int n = model.dof();
  if (out->qdd.size() != n) *out = ForwardDynamicsJacobians(n);
  // f itself, with M and its factorisation left in the real workspace.
  auto& real = data.workspaces().real;
  real.q = q;
  real.qd = qd;
  real.tau = tau;
  internal::ForwardDynamicsInWorkspace(model, m_l, real);
  out->qdd = real.qdd;
  // Differentiating M(q) f + h(q, q') = tau at q'' = f gives df/dx = -M^-1 dID/dx for x in
  // (q, q', m_l) and df/dtau = M^-1: one Jet pass of inverse dynamics instead of a Jet forward
  // dynamics (n + 1 passes and a Jet Cholesky).
  auto& ws = data.workspaces().jet;
  auto& d_id = data.workspaces().inverse_dynamics_jacobian;  // n x (2n + 1)
  const int inputs = 2 * n + 1;
  for (int k = 0; k < n; ++k) ws.qdd[k] = Jet(real.qdd[k]);
  for (int first = 0; first < inputs; first += kChunk) {
    Jet m_l_jet(m_l);
    for (int k = 0; k < n; ++k) {
      ws.q[k] = Jet(q[k]);
      ws.qd[k] = Jet(qd[k]);
    }
    for (int d = 0; d < kChunk && first + d < inputs; ++d) {
      const int input = first + d;
      if (input < n) {
        ws.q[input].v[d] = 1.0;
      } else if (input < 2 * n) {
        ws.qd[input - n].v[d] = 1.0;
      } else {
        m_l_jet.v[d] = 1.0;
      }
    }
    internal::Positions(model, ws.q.data(), ws.recursion);
    internal::Motion(model, ws.qd.data(), ws.qdd.data(), true, /*driven=*/true, ws.recursion);
    internal::Forces(model, m_l_jet, true, ws.recursion, ws.tau.data());
    for (int d = 0; d < kChunk && first + d < inputs; ++d) {
      for (int row = 0; row < n; ++row) d_id(row, first + d) = ws.tau[row].v[d];
    }
  }
  out->d_q = -real.llt.solve(d_id.leftCols(n));
  out->d_qd = -real.llt.solve(d_id.middleCols(n, n));
  out->d_m_l = -real.llt.solve(d_id.col(2 * n));
  out->d_tau = real.llt.solve(MatrixXd::Identity(n, n));
}

namespace {

// World-frame position, velocity and gravity-offset acceleration of the tool point, after
// Positions() and Motion() ran on r.
void ToolMotion(const Model& model, const internal::Recursion<double>& r, Eigen::Vector3d* p,
                Eigen::Vector3d* v, Eigen::Vector3d* a_offset) {
  const int b = model.tool.body;
  const Eigen::Vector3d& o = model.tool.offset_m;
  *p = r.world_p[b] + r.world_R[b] * o;
  *v = r.world_R[b] * (r.v[b] + r.w[b].cross(o));
  *a_offset = r.world_R[b] * internal::PointAcceleration(r, b, Eigen::Vector3d(o));
}

void ToolJacobian(const Model& model, const internal::Recursion<double>& r,
                  const Eigen::Vector3d& tool_p, Ref<MatrixXd> jacobian,
                  Ref<MatrixXd>* angular_jacobian = nullptr) {
  jacobian.setZero();
  if (angular_jacobian != nullptr) angular_jacobian->setZero();
  // A dof moves the tool when its body is the tool body or one of its ancestors.
  for (int i = model.tool.body; i >= 0; i = model.bodies[i].parent) {
    const Body& b = model.bodies[i];
    if (b.dof < 0) continue;
    const Eigen::Vector3d axis_world = r.world_R[i] * b.axis;
    jacobian.col(b.dof) = axis_world.cross(tool_p - r.world_p[i]);
    if (angular_jacobian != nullptr) angular_jacobian->col(b.dof) = axis_world;
  }
}

}  // namespace

void ComputeToolKinematics(const Model& model, DynamicsData& data, const Ref<const VectorXd>& q,
                           const Ref<const VectorXd>& qd, const Ref<const VectorXd>& qdd,
                           ToolKinematics* out) {
  auto& r = data.workspaces().real.recursion;
  internal::Positions(model, q.data(), r);
  internal::Motion(model, qd.data(), qdd.data(), false, /*driven=*/true, r);
  ToolMotion(model, r, &out->position_m, &out->velocity_m_s, &out->acceleration_m_s2);
  if (out->jacobian.cols() != model.dof()) out->jacobian.resize(3, model.dof());
  if (out->angular_jacobian.cols() != model.dof()) out->angular_jacobian.resize(3, model.dof());
  const int b = model.tool.body;
  out->rotation = r.world_R[b];
  out->angular_velocity_rad_s = r.world_R[b] * r.w[b];
  out->angular_acceleration_rad_s2 = r.world_R[b] * r.wd[b];
  Ref<MatrixXd> angular(out->angular_jacobian);
  ToolJacobian(model, r, out->position_m, out->jacobian, &angular);
}

void ComputeToolJacobian(const Model& model, DynamicsData& data, const Ref<const VectorXd>& q,
                         Eigen::Vector3d* position_m, Ref<MatrixXd> jacobian) {
  auto& r = data.workspaces().real.recursion;
  internal::Positions(model, q.data(), r);
  const int b = model.tool.body;
  *position_m = r.world_p[b] + r.world_R[b] * model.tool.offset_m;
  ToolJacobian(model, r, *position_m, jacobian);
}

void ComputeToolFrameJacobian(const Model& model, DynamicsData& data, const Ref<const VectorXd>& q,
                              Eigen::Vector3d* position_m, Eigen::Matrix3d* rotation,
                              Ref<MatrixXd> jacobian, Ref<MatrixXd> angular_jacobian) {
  auto& r = data.workspaces().real.recursion;
  internal::Positions(model, q.data(), r);
  const int b = model.tool.body;
  *position_m = r.world_p[b] + r.world_R[b] * model.tool.offset_m;
  *rotation = r.world_R[b];
  ToolJacobian(model, r, *position_m, jacobian, &angular_jacobian);
}

ZmpTerms ComputeZmp(const Model& model, DynamicsData& data, const Ref<const VectorXd>& q,
                    const Ref<const VectorXd>& qd, const Ref<const VectorXd>& qdd) {
  DLCC_DEMAND(model.support.has_value());
  auto& r = data.workspaces().real.recursion;
  internal::Positions(model, q.data(), r);
  internal::Motion(model, qd.data(), qdd.data(), true, /*driven=*/true, r);
  double terms[4];
  internal::Zmp(model, r, terms);
  ZmpTerms z{terms[0], terms[1], terms[2], terms[3]};
  z.lower_x_m = model.support->LowerX(data.time_s());
  z.upper_x_m = model.support->UpperX(data.time_s());
  return z;
}

std::array<double, 2> ZmpExcessBySide(const ZmpTerms& z, double m_l, double lower, double upper, double weight) {
  const double N = z.N(m_l), D = z.D(m_l);
  return {(N - upper * D) / weight, (lower * D - N) / weight};
}

double ZmpUndividedExcess(const ZmpTerms& z, double m_l, double lower, double upper, double weight) {
  const std::array<double, 2> excess = ZmpExcessBySide(z, m_l, lower, upper, weight);
  return std::max(excess[0], excess[1]);
}

double RestWeight(const Model& model, DynamicsData& data) {
  DLCC_DEMAND(model.support.has_value());
  const VectorXd zero = VectorXd::Zero(model.dof());
  auto& r = data.workspaces().real.recursion;
  internal::Positions(model, zero.data(), r);
  internal::Motion(model, zero.data(), zero.data(), true, /*driven=*/false, r);
  double terms[4];
  internal::Zmp(model, r, terms);
  const double weight = terms[2];
  DLCC_DEMAND(weight > 0.0);
  return weight;
}

void ComputeZmpDerivatives(const Model& model, DynamicsData& data, const Ref<const VectorXd>& q,
                           const Ref<const VectorXd>& qd, const Ref<const VectorXd>& qdd,
                           ZmpDerivatives* out) {
  DLCC_DEMAND(model.support.has_value());
  const int n = model.dof();
  auto& ws = data.workspaces().jet;
  for (auto* m : {&out->numerator_0, &out->numerator_p, &out->denominator_0, &out->denominator_p}) {
    m->resize(3 * n);
  }
  const int inputs = 3 * n;
  Jet terms[4];
  for (int first = 0; first < inputs; first += kChunk) {
    for (int k = 0; k < n; ++k) {
      ws.q[k] = Jet(q[k]);
      ws.qd[k] = Jet(qd[k]);
      ws.qdd[k] = Jet(qdd[k]);
    }
    for (int d = 0; d < kChunk && first + d < inputs; ++d) {
      const int input = first + d;
      if (input < n) {
        ws.q[input].v[d] = 1.0;
      } else if (input < 2 * n) {
        ws.qd[input - n].v[d] = 1.0;
      } else {
        ws.qdd[input - 2 * n].v[d] = 1.0;
      }
    }
    internal::Positions(model, ws.q.data(), ws.recursion);
    internal::Motion(model, ws.qd.data(), ws.qdd.data(), true, /*driven=*/true, ws.recursion);
    internal::Zmp(model, ws.recursion, terms);
    for (int d = 0; d < kChunk && first + d < inputs; ++d) {
      out->numerator_0[first + d] = terms[0].v[d];
      out->numerator_p[first + d] = terms[1].v[d];
      out->denominator_0[first + d] = terms[2].v[d];
      out->denominator_p[first + d] = terms[3].v[d];
    }
  }
  out->value = ZmpTerms{terms[0].a, terms[1].a, terms[2].a, terms[3].a};
  out->value.lower_x_m = model.support->LowerX(data.time_s());
  out->value.upper_x_m = model.support->UpperX(data.time_s());
}

double MechanicalEnergy(const Model& model, DynamicsData& data, const Ref<const VectorXd>& q,
                        const Ref<const VectorXd>& qd, double m_l) {
  auto& r = data.workspaces().real.recursion;
  internal::Positions(model, q.data(), r);
  internal::Motion(model, qd.data(), static_cast<const double*>(nullptr), false, /*driven=*/true, r);
  double energy = 0.0;
  auto point = [&](double mass, int i, const Eigen::Vector3d& offset) {
    const Eigen::Vector3d x = r.world_p[i] + r.world_R[i] * offset;
    const Eigen::Vector3d v = r.v[i] + r.w[i].cross(offset);  // body frame, same norm
    energy += 0.5 * mass * v.squaredNorm() - mass * model.gravity_m_s2.dot(x);
  };
  for (size_t i = 0; i < model.bodies.size(); ++i) {
    const Body& b = model.bodies[i];
    point(b.inertia.mass_kg, static_cast<int>(i), b.inertia.com_m);
    energy += 0.5 * r.w[i].dot(b.inertia.inertia_com_kgm2 * r.w[i]);
    if (b.dof >= 0) energy += 0.5 * b.armature_kgm2 * qd[b.dof] * qd[b.dof];
  }
  const PayloadBody& payload = model.tool.payload;
  if (payload.IsPointAtTool()) {
    point(model.tool.tip_mass_kg + m_l, model.tool.body, model.tool.offset_m);
  } else {
    const Eigen::Vector3d& w = r.w[model.tool.body];
    point(model.tool.tip_mass_kg, model.tool.body, model.tool.offset_m);
    point(m_l, model.tool.body, model.tool.offset_m + payload.com_offset_m);
    energy += 0.5 * m_l * w.dot(payload.inertia_per_kg_m2 * w);
  }
  return energy;
}

}  // namespace dlcc::engine
