// The headline numbers against computations that share no code with the engine: arm2's
// dynamics written out by hand (the textbook two-link arm in a vertical plane), its inverse
// kinematics in closed form, a rotor's held-torque optimum in closed form, and a single-shooting
// optimal control of the continuous robot (fixed-step RK4 under the held torque, Ipopt with
// central finite differences). None of them reads an earlier output of dlcc.
//
// * static capacity of arm2-line (both end poses): the torque rows at rest, solved for m_l;
// * torque-only DLCC of arm2-line (given path): the torque-speed rows along the closed-form
//   path, minimised over 200,001 samples;
// * refined DLCC of a rotor on an odd grid, where the held-torque optimum differs from the
//   continuous bang-bang and from the Euler optimum (so the refinement has to move);
// * refined DLCC of the shipped arm2-line example against the single-shooting reference.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include <Eigen/Dense>
#include <coin/IpIpoptApplication.hpp>
#include <coin/IpSolveStatistics.hpp>
#include <coin/IpTNLP.hpp>
#include <gtest/gtest.h>

#include "engine/dynamics/dynamics.h"
#include "engine/given_path/given_path.h"
#include "engine/ilp/starts.h"
#include "engine/model/builders.h"
#include "engine/study/optimal_study.h"
#include "jobs/job.h"
#include "tests/support/example_jobs.h"

namespace dlcc {
namespace {

using Eigen::Vector2d;
using Eigen::Matrix2d;

// ------------------------------------------------------------------ arm2 by hand
// engine/model/presets.cc (Table 1 of the paper, and docs' ASSUMPTIONS): two links of 0.245 m
// and 0.135 kg, centre of mass at mid-link, 0.054 kg m^2 about it; 0.11 kg of end effector plus
// the payload at the tip; motors k1 = 17 N m, w0 = 2.5 rad/s; angles from +x towards +z
// (up), gravity 9.81 m/s^2 along -z.
struct HandArm2 {
  double L = 0.245, m = 0.135, lc = 0.245 / 2, I = 0.054, tip = 0.11, g = 9.81;
  double k1 = 17.0, w0 = 2.5;
  double k2() const { return k1 / w0; }

  // M(q) q'' + c(q, q') + G(q) = tau, with the payload m_l at the tip.
  struct Terms {
    Matrix2d M;
    Vector2d c, G;
  };
  Terms At(const Vector2d& q, const Vector2d& qd, double m_l) const {
    const double mt = tip + m_l;
    const double J1 = I + m * lc * lc;                // link 1 about joint 1
    const double J2 = I + m * lc * lc + mt * L * L;   // link 2 and the tip about joint 2
    const double s2 = m * lc + mt * L;                // first moment of link 2 and the tip
    const double mu2 = m + mt;
    const double c2 = std::cos(q[1]), h = L * s2 * std::sin(q[1]);
    Terms t;
    t.M << J1 + J2 + mu2 * L * L + 2 * L * s2 * c2, J2 + L * s2 * c2, J2 + L * s2 * c2, J2;
    t.c << -h * (2 * qd[0] * qd[1] + qd[1] * qd[1]), h * qd[0] * qd[0];
    const double c1 = std::cos(q[0]), c12 = std::cos(q[0] + q[1]);
    t.G << g * ((m * lc + mu2 * L) * c1 + s2 * c12), g * s2 * c12;
    return t;
  }
  Vector2d Forward(const Vector2d& q, const Vector2d& qd, const Vector2d& tau, double m_l) const {
    const Terms t = At(q, qd, m_l);
    return t.M.ldlt().solve(tau - t.c - t.G);
  }
  Vector2d Inverse(const Vector2d& q, const Vector2d& qd, const Vector2d& qdd, double m_l) const {
    const Terms t = At(q, qd, m_l);
    return t.M * qdd + t.c + t.G;
  }
  // Elbow-up branch (q2 > 0), the branch arm2-line's IK seed picks.
  Vector2d Ik(const Vector2d& x) const {
    const double c2 = (x.squaredNorm() - 2 * L * L) / (2 * L * L);
    const double q2 = std::acos(c2);
    return {std::atan2(x[1], x[0]) - std::atan2(L * std::sin(q2), L + L * c2), q2};
  }
  Matrix2d Jacobian(const Vector2d& q) const {
    const double s1 = std::sin(q[0]), c1 = std::cos(q[0]);
    const double s12 = std::sin(q[0] + q[1]), c12 = std::cos(q[0] + q[1]);
    Matrix2d J;
    J << -L * s1 - L * s12, -L * s12, L * c1 + L * c12, L * c12;
    return J;
  }
  // The joint state on a Cartesian path point with tool velocity xd and acceleration xdd.
  void JointState(const Vector2d& x, const Vector2d& xd, const Vector2d& xdd, Vector2d* q,
                  Vector2d* qd, Vector2d* qdd) const {
    *q = Ik(x);
    const Matrix2d J = Jacobian(*q);
    *qd = J.lu().solve(xd);
    const double w1 = (*qd)[0], w12 = (*qd)[0] + (*qd)[1];
    const double s1 = std::sin((*q)[0]), c1 = std::cos((*q)[0]);
    const double s12 = std::sin((*q)[0] + (*q)[1]), c12 = std::cos((*q)[0] + (*q)[1]);
    const Vector2d centripetal(-L * c1 * w1 * w1 - L * c12 * w12 * w12,
                               -L * s1 * w1 * w1 - L * s12 * w12 * w12);
    *qdd = J.lu().solve(xdd - centripetal);
  }
};

// The largest m_l for which every row a + m_l b <= c holds (m_l >= 0 assumed feasible).
struct LargestPayload {
  double kg = std::numeric_limits<double>::infinity();
  void Row(double a, double b, double c) {
    if (b > 0) kg = std::min(kg, (c - a) / b);
  }
  // k2 qd - k1 <= tau(m_l) <= k1 - k2 qd, tau = a + m_l b (Eq. 30).
  void TorqueSpeed(double a, double b, double k1, double k2qd) {
    Row(a, b, k1 - k2qd);
    Row(-a, -b, k1 + k2qd);
  }
};

TEST(HandReference, Arm2DynamicsAreTheEngines) {
  // Not a check of the engine (dynamics_test.cc has Newton-Euler against autodiff and energy):
  // the guard that the hand model below is the same robot.
  const jobs::Job job = testing_support::LoadExample("arm2-line.json");
  const HandArm2 hand;
  engine::DynamicsData data(job.model);
  for (int k = 0; k < 5; ++k) {
    const Vector2d q(0.3 * k - 0.5, 2.6 - 0.4 * k), qd(1.0 - 0.3 * k, 0.7 * k - 1.1);
    const Vector2d tau(3.0 - k, 1.5 * k - 2.0);
    const double m_l = 1.3 * k;
    Eigen::VectorXd qdd(2);
    engine::ForwardDynamics(job.model, data, q, qd, tau, m_l, qdd);
    EXPECT_LE((hand.Forward(q, qd, tau, m_l) - qdd).norm(), 1e-12 * (1 + qdd.norm())) << k;
  }
}

// The task of arm2-line.json, in closed form: the tool on the straight line from (0.069, 0.1035)
// to (0.3, 0.3) m under the cubic time law s = 3 u^2 - 2 u^3, u = t / T, T = 1 s.
struct Arm2Line {
  Vector2d a{0.069, 0.1035}, b{0.3, 0.3};
  double T = 1.0;
  void At(double t, Vector2d* x, Vector2d* xd, Vector2d* xdd) const {
    const double u = t / T;
    const double s = 3 * u * u - 2 * u * u * u, sd = (6 * u - 6 * u * u) / T, sdd = (6 - 12 * u) / (T * T);
    *x = a + s * (b - a);
    *xd = sd * (b - a);
    *xdd = sdd * (b - a);
  }
};

TEST(HandReference, StaticCapacityOfArm2LineByHand) {
  // At rest tau = G(q, m_l), affine in m_l, against |tau| <= k1.
  const jobs::Job job = testing_support::LoadExample("arm2-line.json");
  const engine::GivenPathResult given =
      engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
  const HandArm2 hand;
  const Arm2Line line;
  auto capacity = [&](const Vector2d& x) {
    const Vector2d q = hand.Ik(x), zero = Vector2d::Zero();
    const Vector2d a = hand.Inverse(q, zero, zero, 0.0), b = hand.Inverse(q, zero, zero, 1.0) - a;
    LargestPayload most;
    for (int i = 0; i < 2; ++i) most.TorqueSpeed(a[i], b[i], hand.k1, 0.0);
    return most.kg;
  };
  const double start = capacity(line.a), end = capacity(line.b);
  ASSERT_TRUE(given.static_capacity_start_kg && given.static_capacity_end_kg && given.static_capacity_kg);
  // Both are one division of closed-form terms; the engine's end poses come from its numerical
  // IK (converged to about 1e-10 rad, 4e-11 relative in the capacity measured): 1e-9 relative.
  EXPECT_NEAR(*given.static_capacity_start_kg, start, 1e-9 * start);
  EXPECT_NEAR(*given.static_capacity_end_kg, end, 1e-9 * end);
  EXPECT_NEAR(*given.static_capacity_kg, std::min(start, end), 1e-9 * end);
  std::printf("static capacity by hand: start %.12f kg, end %.12f kg\n", start, end);
}

TEST(HandReference, TorqueOnlyDlccOfArm2LineByHand) {
  // The torque-speed rows along the closed-form path, each affine in m_l, at 200,001 samples.
  // The sampled minimum of a smooth bound misses the true one by at most (dt/2)^2/2 times its
  // curvature: about 1e-11 relative here, so 1e-9 is the tolerance (the engine refines the
  // binding row between its samples by golden section to 1e-11 s).
  const jobs::Job job = testing_support::LoadExample("arm2-line.json");
  const engine::GivenPathResult given =
      engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
  ASSERT_TRUE(given.torque_only_dlcc_kg);
  const HandArm2 hand;
  const Arm2Line line;
  LargestPayload most;
  double at = 0.0;
  const int samples = 200001;
  for (int k = 0; k < samples; ++k) {
    const double t = line.T * k / (samples - 1);
    Vector2d x, xd, xdd, q, qd, qdd;
    line.At(t, &x, &xd, &xdd);
    hand.JointState(x, xd, xdd, &q, &qd, &qdd);
    const Vector2d a = hand.Inverse(q, qd, qdd, 0.0), b = hand.Inverse(q, qd, qdd, 1.0) - a;
    const double before = most.kg;
    for (int i = 0; i < 2; ++i) most.TorqueSpeed(a[i], b[i], hand.k1, hand.k2() * qd[i]);
    if (most.kg < before) at = t;
  }
  EXPECT_NEAR(*given.torque_only_dlcc_kg, most.kg, 1e-9 * most.kg);
  // arm2-line's other rows (joint limits, jerk) pass, so its DLCC is the torque-only one.
  EXPECT_NEAR(given.dlcc_kg, most.kg, 1e-9 * most.kg);
  EXPECT_NEAR(given.limited_by.time_s, at, 1e-5);  // twice the 5e-6 s sample spacing
  std::printf("torque-only DLCC by hand: %.12f kg at t = %.5f s (dlcc %.12f kg at %.5f s)\n", most.kg,
              at, *given.torque_only_dlcc_kg, given.limited_by.time_s);
}

// ------------------------------------------------------------------ a rotor, held torque
// One link (inertia J0 about its joint, payload at L), no gravity, |tau| <= k1 (w0 far away),
// rest to rest through theta in T on m = 2p + 1 intervals of h = T / m with the torque held on
// each. u_j on interval j adds u_j h^2 (m - j - 1/2) / J to the final angle and u_j h / J to the
// final speed, so the largest J solves max sum u_j (m - j - 1/2) s.t. sum u_j = 0, |u_j| <= k1:
// +k1 on the first p, 0 on the middle one, -k1 on the last p, sum = k1 p (p + 1), and
// J = k1 h^2 p (p + 1) / theta, m_l = (J - J0) / L^2. For m = 21 that is 0.23% below the
// continuous bang-bang k1 T^2 / (4 theta), and the Euler grid's optimum is different again.
TEST(HandReference, RefinedDlccOfARotorIsTheHeldTorqueOptimum) {
  const double L = 0.5, J0 = 0.01, k1 = 2.0, theta = 1.0, T = 1.0;
  const int p = 10, m = 2 * p + 1;
  engine::PlanarChainSpec spec;
  engine::PlanarLinkSpec link;
  link.length_m = L;
  link.mass_kg = 1.0;
  link.com_m = 0.0;
  link.inertia_kgm2 = J0;
  link.motor = {k1, 1e6};
  spec.links.push_back(link);
  engine::Model model = engine::BuildPlanarChain(spec);
  model.gravity_m_s2.setZero();
  engine::Task task;
  task.space = engine::Task::Space::kJoint;
  task.path = engine::Curve::Spline({Eigen::VectorXd::Constant(1, 0.0), Eigen::VectorXd::Constant(1, theta)});
  task.time_law = engine::TimeLaw::kCubic;
  task.duration_s = T;
  engine::ConstraintSet constraints;
  constraints.joint_limits = false;
  engine::OptimalStudyOptions options;
  options.intervals = m;
  options.ipopt_crosscheck = false;
  options.static_bound = false;  // no gravity: nothing to hold at rest
  options.starts = {engine::StartSpec{}};
  const engine::OptimalStudyResult study =
      engine::RunOptimalStudy(model, task, constraints, options, 0.0, engine::ThreadExecutor(1));
  ASSERT_GE(study.best, 0);
  ASSERT_TRUE(study.refined && study.refined->verification);
  ASSERT_TRUE(study.refined->reached_tolerance) << study.refined->verification->message;
  const double h = T / m;
  const double held = (k1 * h * h * p * (p + 1) / theta - J0) / (L * L);
  const double bang_bang = (k1 * T * T / (4 * theta) - J0) / (L * L);
  const double refined = study.refined->result.trajectory.m_l;
  const double euler = study.starts[study.best].result.trajectory.m_l;
  // The motor line's slope k1 / w0 = 2e-6 N m s/rad moves the optimum by about 1e-7 relative
  // (measured), and the refinement holds its rows to 1e-6 of their size: 1e-5 relative.
  EXPECT_NEAR(refined, held, 1e-5 * held);
  EXPECT_GT(std::abs(held - bang_bang), 1e-3 * held);  // the case tells the two apart
  // (The Euler grid reaches the same optimum: its final angle weighs u_j by m - 1 - j, which
  // differs from m - j - 1/2 by a constant that sum u_j = 0 cancels. The refinement's own value
  // is what is checked here; arm2-line below is where it differs from Euler's.)
  std::printf("rotor, m = %d: refined %.9f kg, held-torque closed form %.9f kg, Euler %.9f kg, "
              "continuous bang-bang %.9f kg\n", m, refined, held, euler, bang_bang);
}

// ------------------------------------------------------------------ arm2-line, single shooting
// max m_l over the held torques u_0..u_{m-1} of the continuous robot: the state from rest at the
// start pose by RK4 with `substeps` fixed steps per interval; at rest at the end pose; every
// torque-speed row at every RK4 node; the interval jerks of docs/METHOD.md
// section 8, (f(x_{j+1}, u_{j+1}) - f(x_j, u_j)) / h (the last with u_{m-1}), within the limit.
class SingleShooting : public Ipopt::TNLP {
 public:
  using Index = Ipopt::Index;
  using Number = Ipopt::Number;

  SingleShooting(const HandArm2& arm, Vector2d q0, Vector2d qT, double T, int m, int substeps,
                 double jerk_max, std::vector<double> start)
      : arm_(arm), q0_(q0), qT_(qT), T_(T), m_(m), sub_(substeps), jerk_max_(jerk_max),
        x_(std::move(start)) {}

  int rows() const { return 4 + 2 * m_ + 2 * m_ * (sub_ + 1); }
  // The held torques u_0..u_k (and m_l) that row r depends on: k + 1, or m for all.
  int Intervals(int r) const {
    if (r < 4) return m_;
    if (r < 4 + 2 * m_) return std::min((r - 4) / 2 + 2, m_);  // a jerk row reads u_{j+1}
    return (r - 4 - 2 * m_) / (2 * (sub_ + 1)) + 1;
  }
  // The joint angles at every RK4 node of x (the joint limits, checked after the solve: they
  // are far from binding on arm2-line, and rows that never bind only slow Ipopt down).
  std::vector<Vector2d> Angles(const std::vector<double>& x) const {
    std::vector<double> g;
    std::vector<Eigen::Vector4d> node;
    std::vector<Vector2d> angles;
    Constraints(x.data(), g, node, 0, &angles);
    return angles;
  }
  std::vector<double> solution;
  Ipopt::SolverReturn status = Ipopt::UNASSIGNED;

  // g: [final q - qT, final qd] (4), jerks (2 m), per interval j and RK4 node k of it, per joint:
  // tau + k2 qd (torque-speed, within +-k1). `node` holds the state at each
  // interval's start; from `first` > 0 on, the rows of earlier intervals and their nodes are
  // taken as they are in g and node (a finite difference in u_first leaves them unchanged).
  void Constraints(const Number* x, std::vector<double>& g, std::vector<Eigen::Vector4d>& node,
                   int first = 0, std::vector<Vector2d>* angles = nullptr) const {
    const double h = T_ / m_, dt = h / sub_, m_l = x[2 * m_];
    auto u = [&](int j) { return Vector2d(x[2 * j], x[2 * j + 1]); };
    auto f = [&](const Eigen::Vector4d& s, const Vector2d& tau) {
      Eigen::Vector4d d;
      d << s.tail<2>(), arm_.Forward(s.head<2>(), s.tail<2>(), tau, m_l);
      return d;
    };
    g.resize(rows());
    node.resize(m_ + 1);
    if (first == 0) node[0] << q0_, Vector2d::Zero();
    Eigen::Vector4d s = node[first];
    int row = 4 + 2 * m_ + 2 * (sub_ + 1) * first;
    for (int j = first; j < m_; ++j) {
      for (int k = 0; k <= sub_; ++k) {
        if (k > 0) {
          const Eigen::Vector4d a = f(s, u(j)), b = f(s + dt / 2 * a, u(j)), c = f(s + dt / 2 * b, u(j)),
                                d = f(s + dt * c, u(j));
          s += dt / 6 * (a + 2 * b + 2 * c + d);
        }
        for (int i = 0; i < 2; ++i) g[row++] = u(j)[i] + arm_.k2() * s[2 + i];
        if (angles != nullptr) angles->push_back(s.head<2>());
      }
      node[j + 1] = s;
    }
    g[0] = s[0] - qT_[0];
    g[1] = s[1] - qT_[1];
    g[2] = s[2];
    g[3] = s[3];
    for (int j = std::max(first - 1, 0); j < m_; ++j) {
      const Vector2d here = f(node[j], u(j)).tail<2>();
      const Vector2d next = f(node[j + 1], u(std::min(j + 1, m_ - 1))).tail<2>();
      const Vector2d jerk = (next - here) / h;
      g[4 + 2 * j] = jerk[0];
      g[5 + 2 * j] = jerk[1];
    }
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = 2 * m_ + 1;
    m = rows();
    nnz_jac_g = 0;
    for (int r = 0; r < m; ++r) nnz_jac_g += 2 * Intervals(r) + 1;
    nnz_h_lag = 0;
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index, Number* g_l, Number* g_u) override {
    for (Index k = 0; k < n; ++k) {
      x_l[k] = -1e19;
      x_u[k] = 1e19;
    }
    x_l[n - 1] = 0.0;
    for (int r = 0; r < 4; ++r) g_l[r] = g_u[r] = 0.0;
    for (int r = 4; r < 4 + 2 * m_; ++r) {
      g_l[r] = -jerk_max_;
      g_u[r] = jerk_max_;
    }
    for (int r = 4 + 2 * m_; r < rows(); ++r) {
      g_l[r] = -arm_.k1;
      g_u[r] = arm_.k1;
    }
    return true;
  }
  bool get_starting_point(Index n, bool, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    std::copy(x_.begin(), x_.end(), x);
    return n == static_cast<Index>(x_.size());
  }
  bool eval_f(Index n, const Number* x, bool, Number& obj) override {
    obj = -x[n - 1];
    return true;
  }
  bool eval_grad_f(Index n, const Number*, bool, Number* grad) override {
    std::fill(grad, grad + n, 0.0);
    grad[n - 1] = -1.0;
    return true;
  }
  bool eval_g(Index, const Number* x, bool, Index m, Number* g) override {
    std::vector<double> values;
    std::vector<Eigen::Vector4d> node;
    Constraints(x, values, node);
    std::copy(values.begin(), values.begin() + m, g);
    return true;
  }
  // Central differences: truncation ~ step^2, rounding ~ 1e-16 / step; both near 1e-11 here.
  bool eval_jac_g(Index n, const Number* x, bool, Index m, Index, Index* iRow, Index* jCol,
                  Number* values) override {
    if (values == nullptr) {
      for (Index r = 0, k = 0; r < m; ++r) {
        for (Index c = 0; c < 2 * Intervals(r); ++c, ++k) {
          iRow[k] = r;
          jCol[k] = c;
        }
        iRow[k] = r;
        jCol[k++] = n - 1;
      }
      return true;
    }
    std::vector<double> at(x, x + n), base, up, down, dense(static_cast<size_t>(m) * n);
    std::vector<Eigen::Vector4d> base_node, node;
    Constraints(x, base, base_node);
    for (Index c = 0; c < n; ++c) {
      const int first = c < 2 * m_ ? c / 2 : 0;  // u_j moves nothing before interval j
      const double step = 1e-5 * std::max(1.0, std::abs(x[c]));
      at[c] = x[c] + step;
      up = base, node = base_node;
      Constraints(at.data(), up, node, first);
      at[c] = x[c] - step;
      down = base, node = base_node;
      Constraints(at.data(), down, node, first);
      at[c] = x[c];
      for (Index r = 0; r < m; ++r) dense[r * n + c] = (up[r] - down[r]) / (2 * step);
    }
    for (Index r = 0, k = 0; r < m; ++r) {
      for (Index c = 0; c < 2 * Intervals(r); ++c) values[k++] = dense[r * n + c];
      values[k++] = dense[r * n + n - 1];
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn s, Index n, const Number* x, const Number*, const Number*,
                         Index, const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    status = s;
    solution.assign(x, x + n);
  }

 private:
  HandArm2 arm_;
  Vector2d q0_, qT_;
  double T_;
  int m_, sub_;
  double jerk_max_;
  std::vector<double> x_;
};

TEST(HandReference, RefinedDlccOfArm2LineMatchesSingleShooting) {
  const jobs::Job job = testing_support::LoadExample("arm2-line.json");
  const engine::GivenPathResult given =
      engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
  engine::OptimalStudyOptions options = job.optimal;
  options.ipopt_crosscheck = false;
  const engine::OptimalStudyResult study = engine::RunOptimalStudy(
      job.model, job.task, job.constraints, options, given.dlcc_kg, engine::ThreadExecutor(2));
  ASSERT_TRUE(study.refined && study.refined->verification);
  ASSERT_TRUE(study.refined->verification->verified()) << study.refined->verification->message;
  const engine::DiscreteTrajectory& refined = study.refined->result.trajectory;
  const int m = refined.intervals();

  const HandArm2 hand;
  const Arm2Line line;
  // The end poses from the closed-form IK; the reference starts from the refined torques with
  // the given path's payload (3.14 kg against 4.70 kg: off the end state by far).
  const Vector2d q0 = hand.Ik(line.a), qT = hand.Ik(line.b);
  std::vector<double> start;
  for (const Eigen::VectorXd& tau : refined.tau) start.insert(start.end(), {tau[0], tau[1]});
  start.push_back(given.dlcc_kg);
  constexpr int kSubsteps = 8;
  auto* shooting = new SingleShooting(hand, q0, qT, line.T, m, kSubsteps,
                                      (*job.constraints.jerk_max_rad_s3)[0], start);
  const Ipopt::SmartPtr<Ipopt::TNLP> nlp = shooting;
  const Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetStringValue("hessian_approximation", "limited-memory");
  app->Options()->SetNumericValue("tol", 1e-10);
  app->Options()->SetNumericValue("constr_viol_tol", 1e-10);
  app->Options()->SetNumericValue("bound_relax_factor", 0.0);
  app->Options()->SetIntegerValue("max_iter", 1000);
  ASSERT_EQ(app->Initialize(), Ipopt::Solve_Succeeded);
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(nlp);
  ASSERT_EQ(status, Ipopt::Solve_Succeeded) << "Ipopt status " << status;  // "converged" only
  const double reference = shooting->solution.back();
  // The joint limits (|q1| <= 3.1, |q2| <= 2.8 rad) hold on the reference without their rows.
  for (const Vector2d& q : shooting->Angles(shooting->solution)) {
    ASSERT_LE(std::abs(q[0]), 3.1);
    ASSERT_LE(std::abs(q[1]), 2.8);
  }
  // The refinement holds every row to 1e-6 of its natural size on the dense output, the
  // reference at its 9 RK4 nodes per interval (RK4 error about 1e-10): the two optima differ by
  // those residuals times the rows' multipliers. Measured 3.7e-8 relative (the README's figure);
  // 1e-7 holds that with a factor 2.7.
  EXPECT_NEAR(refined.m_l, reference, 1e-7 * reference);
  // The same torques, interval by interval (the optimum is unique on its active set).
  double worst = 0.0;
  for (int j = 0; j < m; ++j) {
    for (int i = 0; i < 2; ++i) worst = std::max(worst, std::abs(refined.tau[j][i] - shooting->solution[2 * j + i]));
  }
  EXPECT_LE(worst, 1e-5 * hand.k1);  // 8.1e-5 N m measured, 4.8e-6 of the stall torque
  std::printf("arm2-line: refined %.10f kg, single shooting (RK4, %d steps per interval, %d Ipopt "
              "iterations) %.10f kg, relative difference %.2g, largest torque difference %.2g N m\n",
              refined.m_l, kSubsteps, app->Statistics()->IterationCount(), reference,
              (refined.m_l - reference) / reference, worst);
}

}  // namespace
}  // namespace dlcc
