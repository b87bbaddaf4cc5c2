// Property tests of the dynamics on a catalogue of models (2-link planar arm, a 3-link planar
// chain, the biped10 preset, a 6-joint URDF arm): closed-form 2-link equations, M symmetric
// positive definite, forward(inverse) = identity, Jet derivatives against central differences,
// the payload term exactly affine, ZMP at rest = projected COM, the ZMP sign convention, and
// energy conservation of the zero-torque dynamics integrated with SUNDIALS CVODES.
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <variant>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cvodes/cvodes.h>
#include <gtest/gtest.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "engine/dynamics/dynamics.h"
#include "engine/model/builders.h"

namespace dlcc::engine {
namespace {

std::string ReadFile(const std::string& path) {
  std::ifstream file(path);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

Model Planar3() {
  PlanarChainSpec spec;
  spec.name = "planar3";
  spec.base_m = {0.1, 0.3};
  const double lengths[] = {0.4, 0.3, 0.2};
  for (int i = 0; i < 3; ++i) {
    PlanarLinkSpec link;
    link.length_m = lengths[i];
    link.mass_kg = 1.5 - 0.4 * i;
    link.com_m = 0.45 * lengths[i];
    link.inertia_kgm2 = 0.02 / (i + 1);
    link.motor = {30.0, 3.0};
    spec.links.push_back(link);
  }
  spec.tip_mass_kg = 0.3;
  SupportSpec support;
  support.ankle_m = {0.0, 0.0};
  support.heel_m = 0.1;
  support.toe_m = 0.15;
  support.static_masses = {{2.0, {0.02, 0.5}}};
  spec.support = support;
  return BuildPlanarChain(spec);
}

Model Arm6() {
  UrdfSpec spec;
  spec.name = "arm6";
  spec.xml = ReadFile(DLCC_ARM6_URDF);
  for (int i = 1; i <= 6; ++i) {
    const std::string joint = "j" + std::to_string(i);
    spec.active_joints.push_back(joint);
    spec.motors[joint] = Motor{100.0, 3.0};
  }
  spec.tool_link = "tool0";
  spec.tool_offset_m = {0.0, 0.0, 0.05};
  spec.tip_mass_kg = 0.4;
  SupportSpec support;
  support.ankle_m = {0.0, 0.0};
  support.heel_m = 0.2;
  support.toe_m = 0.2;
  spec.support = support;
  ModelOrErrors built = BuildFromUrdf(spec);
  EXPECT_TRUE(std::holds_alternative<Model>(built));
  return std::get<Model>(std::move(built));
}

// A rigid payload off the tool point with a full inertia (a 0.2 x 0.1 x 0.06 m box, turned).
PayloadBody TurnedBox() {
  PayloadBody payload;
  payload.com_offset_m = {0.03, -0.02, 0.08};
  const Eigen::Vector3d sides(0.2, 0.1, 0.06);
  const Eigen::Vector3d box((sides.y() * sides.y() + sides.z() * sides.z()) / 12.0,
                            (sides.x() * sides.x() + sides.z() * sides.z()) / 12.0,
                            (sides.x() * sides.x() + sides.y() * sides.y()) / 12.0);
  const Eigen::Matrix3d R = AxisAngle(Eigen::Vector3d(1.0, 2.0, -0.5).normalized(), 0.7);
  payload.inertia_per_kg_m2 = R * box.asDiagonal() * R.transpose();
  return payload;
}

Model Arm6WithRigidPayload() {
  Model model = Arm6();
  model.name = "arm6_rigid_payload_geared";
  model.tool.payload = TurnedBox();
  // Geared drives on three joints: reflected rotor inertias G^2 J_rotor.
  model.bodies[model.dof_body[0]].armature_kgm2 = 0.4;
  model.bodies[model.dof_body[2]].armature_kgm2 = 0.15;
  model.bodies[model.dof_body[5]].armature_kgm2 = 0.02;
  return model;
}

struct Case {
  std::string name;
  Model model;
};

std::vector<Case> Catalogue() {
  std::vector<Case> cases;
  cases.push_back({"arm2", *BuildPreset("arm2")});
  cases.push_back({"planar3", Planar3()});
  cases.push_back({"biped10", *BuildPreset("biped10")});
  cases.push_back({"arm6", Arm6()});
  cases.push_back({"arm6_rigid_payload_geared", Arm6WithRigidPayload()});
  return cases;
}

struct RandomState {
  Eigen::VectorXd q, qd, qdd, tau;
  double m_l;
};

RandomState Draw(const Model& model, std::mt19937& rng) {
  std::uniform_real_distribution<double> angle(-1.2, 1.2), speed(-2.0, 2.0), mass(0.0, 2.0);
  const int n = model.dof();
  RandomState s{Eigen::VectorXd(n), Eigen::VectorXd(n), Eigen::VectorXd(n), Eigen::VectorXd(n),
                mass(rng)};
  for (int k = 0; k < n; ++k) {
    s.q[k] = angle(rng);
    s.qd[k] = speed(rng);
    s.qdd[k] = 3.0 * speed(rng);
    s.tau[k] = 5.0 * speed(rng);
  }
  return s;
}

double RelativeError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / std::max(1.0, b.norm());
}

TEST(Dynamics, ModelsOfTheCatalogueAreValid) {
  for (const Case& c : Catalogue()) {
    std::string why;
    EXPECT_TRUE(c.model.IsValid(&why)) << c.name << ": " << why;
  }
  EXPECT_EQ(BuildPreset("biped10")->dof(), 2);
  EXPECT_EQ(BuildPreset("biped10")->bodies.size(), 14u);  // 11 revolute joints, 2 tools, root
}

// The textbook 2-link planar arm with a tip mass, written out by hand.
TEST(Dynamics, NewtonEulerMatchesClosedFormTwoLinkArm) {
  const Model model = *BuildPreset("arm2");
  DynamicsData data(model);
  std::mt19937 rng(7);
  const double g = 9.81, l1 = 0.245, l2 = 0.245, m1 = 0.135, m2 = 0.135, r1 = 0.1225,
               r2 = 0.1225, I1 = 0.054, I2 = 0.054;
  for (int trial = 0; trial < 50; ++trial) {
    const RandomState s = Draw(model, rng);
    const double mt = 0.11 + s.m_l;
    const double m2c = m2 + mt;                          // link 2 with the tip
    const double m2r2 = m2 * r2 + mt * l2;               // its first moment about joint 2
    const double d = I2 + m2 * r2 * r2 + mt * l2 * l2;   // its inertia about joint 2
    const double a = I1 + m1 * r1 * r1 + m2c * l1 * l1;
    const double b = m2r2 * l1;
    const double c1 = std::cos(s.q[0]), c2 = std::cos(s.q[1]), s2 = std::sin(s.q[1]);
    const double c12 = std::cos(s.q[0] + s.q[1]);
    Eigen::Matrix2d M;
    M << a + d + 2.0 * b * c2, d + b * c2, d + b * c2, d;
    Eigen::Vector2d C(-b * s2 * (2.0 * s.qd[0] * s.qd[1] + s.qd[1] * s.qd[1]),
                      b * s2 * s.qd[0] * s.qd[0]);
    Eigen::Vector2d G(g * ((m1 * r1 + m2c * l1) * c1 + m2r2 * c12), g * m2r2 * c12);
    const Eigen::Vector2d expected = M * s.qdd + C + G;
    Eigen::VectorXd tau(2);
    InverseDynamics(model, data, s.q, s.qd, s.qdd, s.m_l, tau);
    EXPECT_LT(RelativeError(tau, expected), 1e-12) << tau.transpose() << " vs " << expected.transpose();
    Eigen::MatrixXd Mq(2, 2);
    MassMatrix(model, data, s.q, s.m_l, Mq);
    EXPECT_LT(RelativeError(Mq, M), 1e-12);
  }
}

TEST(Dynamics, MassMatrixIsSymmetricPositiveDefinite) {
  std::mt19937 rng(11);
  for (const Case& c : Catalogue()) {
    DynamicsData data(c.model);
    const int n = c.model.dof();
    for (int trial = 0; trial < 20; ++trial) {
      const RandomState s = Draw(c.model, rng);
      Eigen::MatrixXd M(n, n);
      MassMatrix(c.model, data, s.q, s.m_l, M);
      // Raw Newton-Euler columns are symmetric to round-off before symmetrisation; check the
      // result is positive definite and consistent with inverse dynamics.
      EXPECT_LT((M - M.transpose()).norm(), 1e-12) << c.name;
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(M);
      EXPECT_GT(eigen.eigenvalues().minCoeff(), 0.0) << c.name;
      Eigen::VectorXd tau_a(n), tau_b(n), zero = Eigen::VectorXd::Zero(n);
      InverseDynamics(c.model, data, s.q, s.qd, s.qdd, s.m_l, tau_a);
      InverseDynamics(c.model, data, s.q, s.qd, zero, s.m_l, tau_b);
      EXPECT_LT(RelativeError(tau_a - tau_b, M * s.qdd), 1e-11) << c.name;
    }
  }
}

TEST(Dynamics, ForwardOfInverseIsIdentity) {
  std::mt19937 rng(13);
  for (const Case& c : Catalogue()) {
    DynamicsData data(c.model);
    const int n = c.model.dof();
    for (int trial = 0; trial < 20; ++trial) {
      const RandomState s = Draw(c.model, rng);
      Eigen::VectorXd tau(n), qdd(n);
      InverseDynamics(c.model, data, s.q, s.qd, s.qdd, s.m_l, tau);
      ForwardDynamics(c.model, data, s.q, s.qd, tau, s.m_l, qdd);
      EXPECT_LT(RelativeError(qdd, s.qdd), 1e-10) << c.name;
    }
  }
}

TEST(Dynamics, PayloadTermIsExactlyAffine) {
  std::mt19937 rng(17);
  for (const Case& c : Catalogue()) {
    DynamicsData data(c.model);
    const int n = c.model.dof();
    for (int trial = 0; trial < 20; ++trial) {
      const RandomState s = Draw(c.model, rng);
      Eigen::VectorXd tau_0(n), tau_p(n), tau(n);
      InverseDynamicsSplit(c.model, data, s.q, s.qd, s.qdd, tau_0, tau_p);
      for (double m : {0.0, 0.37, 1.0, 4.2}) {
        InverseDynamics(c.model, data, s.q, s.qd, s.qdd, m, tau);
        EXPECT_LT(RelativeError(tau, tau_0 + m * tau_p), 1e-13) << c.name << " m " << m;
      }
      // tau_p = J^T (a_tool - g) per kg (METHOD section 2), for a point payload; a rigid one is
      // checked by its closed form on a pendulum and by energy conservation below.
      if (!c.model.tool.payload.IsPointAtTool()) continue;
      ToolKinematics tool(n);
      ComputeToolKinematics(c.model, data, s.q, s.qd, s.qdd, &tool);
      const Eigen::VectorXd expected =
          tool.jacobian.transpose() * (tool.acceleration_m_s2 - c.model.gravity_m_s2);
      EXPECT_LT(RelativeError(tau_p, expected), 1e-12) << c.name;
    }
  }
}

TEST(Dynamics, JetDerivativesMatchCentralDifferences) {
  std::mt19937 rng(19);
  for (const Case& c : Catalogue()) {
    DynamicsData data(c.model);
    const int n = c.model.dof();
    ForwardDynamicsJacobians jac(n);
    for (int trial = 0; trial < 5; ++trial) {
      const RandomState s = Draw(c.model, rng);
      ForwardDynamicsDerivatives(c.model, data, s.q, s.qd, s.tau, s.m_l, &jac);
      Eigen::VectorXd f(n), plus(n), minus(n);
      ForwardDynamics(c.model, data, s.q, s.qd, s.tau, s.m_l, f);
      EXPECT_LT(RelativeError(jac.qdd, f), 1e-12) << c.name;
      const double h = 1e-5;
      const double scale = std::max(1.0, f.norm());
      auto check = [&](const Eigen::MatrixXd& analytic, int which, const char* label) {
        for (int k = 0; k < (which == 3 ? 1 : n); ++k) {
          RandomState p = s, m = s;
          switch (which) {
            case 0: p.q[k] += h; m.q[k] -= h; break;
            case 1: p.qd[k] += h; m.qd[k] -= h; break;
            case 2: p.tau[k] += h; m.tau[k] -= h; break;
            default: p.m_l += h; m.m_l -= h; break;
          }
          ForwardDynamics(c.model, data, p.q, p.qd, p.tau, p.m_l, plus);
          ForwardDynamics(c.model, data, m.q, m.qd, m.tau, m.m_l, minus);
          const Eigen::VectorXd numeric = (plus - minus) / (2.0 * h);
          EXPECT_LT((analytic.col(k) - numeric).norm() / scale, 1e-7) << c.name << " d/d" << label << k;
        }
      };
      check(jac.d_q, 0, "q");
      check(jac.d_qd, 1, "qd");
      check(jac.d_tau, 2, "tau");
      check(jac.d_m_l, 3, "m_l");
      // df/dtau is M^-1 exactly.
      Eigen::MatrixXd M(n, n);
      MassMatrix(c.model, data, s.q, s.m_l, M);
      EXPECT_LT(RelativeError(jac.d_tau * M, Eigen::MatrixXd::Identity(n, n)), 1e-10) << c.name;
    }
  }
}

// An independent forward kinematics (Eigen AngleAxis, no Newton-Euler code) for COM positions.
Eigen::Vector3d CenterOfMass(const Model& model, const Eigen::VectorXd& q, double m_l,
                             double* total_mass) {
  std::vector<Eigen::Isometry3d> pose(model.bodies.size());
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  double mass = 0.0;
  for (size_t i = 0; i < model.bodies.size(); ++i) {
    const Body& b = model.bodies[i];
    Eigen::Isometry3d joint = Eigen::Isometry3d::Identity();
    joint.linear() = b.parent_R_joint;
    joint.translation() = b.parent_p_joint;
    if (b.dof >= 0) joint.rotate(Eigen::AngleAxisd(q[b.dof], b.axis));
    pose[i] = b.parent < 0 ? joint : pose[b.parent] * joint;
    moment += b.inertia.mass_kg * (pose[i] * b.inertia.com_m);
    mass += b.inertia.mass_kg;
  }
  const Eigen::Isometry3d& tool = pose[model.tool.body];
  moment += model.tool.tip_mass_kg * (tool * model.tool.offset_m) +
            m_l * (tool * (model.tool.offset_m + model.tool.payload.com_offset_m));
  mass += model.tool.tip_mass_kg + m_l;
  if (model.support) {
    for (const PointMass& s : model.support->static_masses) {
      moment += s.mass_kg * s.position_m;
      mass += s.mass_kg;
    }
  }
  *total_mass = mass;
  return moment / mass;
}

TEST(Dynamics, ZmpAtRestIsTheProjectedCenterOfMass) {
  std::mt19937 rng(23);
  for (const Case& c : Catalogue()) {
    if (!c.model.support) continue;
    DynamicsData data(c.model);
    const int n = c.model.dof();
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
    for (int trial = 0; trial < 10; ++trial) {
      const RandomState s = Draw(c.model, rng);
      double mass = 0.0;
      const Eigen::Vector3d com = CenterOfMass(c.model, s.q, s.m_l, &mass);
      const ZmpTerms zmp = ComputeZmp(c.model, data, s.q, zero, zero);
      EXPECT_NEAR(zmp.X(s.m_l), com.x(), 1e-12) << c.name;
      EXPECT_NEAR(zmp.denominator_0 + s.m_l * zmp.denominator_p, mass * 9.81, 1e-10) << c.name;
    }
  }
}

// METHOD section 3: spinning a body from +x towards +z about its fixed COM needs the ground to
// push at x > 0: x_zmp = I alpha / (m g).
// One 2 kg link of 0.2 m, its joint 0.5 m above a foot reaching 0.1 m either way.
Model OneLinkOnAFoot(double com_m, double inertia_kgm2) {
  PlanarChainSpec spec;
  spec.base_m = {0.0, 0.5};
  PlanarLinkSpec link;
  link.length_m = 0.2;
  link.mass_kg = 2.0;
  link.com_m = com_m;
  link.inertia_kgm2 = inertia_kgm2;
  link.motor = {10.0, 1.0};
  spec.links.push_back(link);
  SupportSpec support;
  support.heel_m = support.toe_m = 0.1;
  spec.support = support;
  return BuildPlanarChain(spec);
}

TEST(Dynamics, ZmpSignOfAngularAcceleration) {
  const Model model = OneLinkOnAFoot(0.0, 0.3);  // COM on the joint axis: it does not move
  DynamicsData data(model);
  Eigen::VectorXd q(1), qd(1), qdd(1);
  q << 0.3;
  qd << 0.0;
  qdd << 4.0;
  const ZmpTerms zmp = ComputeZmp(model, data, q, qd, qdd);
  EXPECT_NEAR(zmp.X(0.0), 0.3 * 4.0 / (2.0 * 9.81), 1e-12);
}

// The undivided ZMP bounds (dynamics.h): while the ground pushes (D > 0) the checks measure the
// ZMP's offset beyond the foot times D / weight; where the motion would need the ground to pull
// (D < 0, the foot lifts) the ratio N / D can still fall inside the foot, but every check flags it.
TEST(Dynamics, ZmpBoundsFlagAGroundThatWouldHaveToPull) {
  const Model model = OneLinkOnAFoot(0.1, 0.01);
  DynamicsData data(model);
  const double weight = RestWeight(model, data);
  EXPECT_NEAR(weight, 2.0 * 9.81, 1e-12);
  Eigen::VectorXd q(1), qd(1), qdd(1);
  q << 1.5707963267948966;  // the link points up: its COM 0.1 m above the joint
  qdd << 0.0;
  // Slow: the COM's centripetal acceleration 0.1 * 4 = 0.4 m/s^2 < g, so the ground pushes.
  qd << 2.0;
  ZmpTerms z = ComputeZmp(model, data, q, qd, qdd);
  ASSERT_GT(z.D(0.0), 0.0);
  std::array<double, 2> excess = ZmpExcessBySide(z, 0.0, -0.1, 0.1, weight);
  EXPECT_NEAR(excess[0], (z.X(0.0) - 0.1) * z.D(0.0) / weight, 1e-15);
  EXPECT_NEAR(excess[1], (-0.1 - z.X(0.0)) * z.D(0.0) / weight, 1e-15);
  EXPECT_LT(std::max(excess[0], excess[1]), 0.0);  // inside the foot
  EXPECT_LT(ZmpUndividedExcess(z, 0.0, -0.1, 0.1, weight), 0.0);
  // Fast: 0.1 * 400 = 40 m/s^2 downwards at the COM, more than g: the ground would have to pull.
  qd << 20.0;
  z = ComputeZmp(model, data, q, qd, qdd);
  ASSERT_LT(z.D(0.0), 0.0);
  EXPECT_GE(z.X(0.0), -0.1);  // the ratio alone would pass: N / D lies inside the foot
  EXPECT_LE(z.X(0.0), 0.1);
  excess = ZmpExcessBySide(z, 0.0, -0.1, 0.1, weight);
  EXPECT_GT(std::max(excess[0], excess[1]), 0.0);
  EXPECT_GT(ZmpUndividedExcess(z, 0.0, -0.1, 0.1, weight), 0.0);
}

// Zero-torque dynamics integrated with CVODES (BDF, dense): energy must be conserved.
struct EnergyProblem {
  const Model* model;
  DynamicsData* data;
  double m_l;
};

int ZeroTorqueRhs(sunrealtype, N_Vector y, N_Vector ydot, void* user) {
  auto* p = static_cast<EnergyProblem*>(user);
  const int n = p->model->dof();
  Eigen::Map<const Eigen::VectorXd> x(N_VGetArrayPointer(y), 2 * n);
  Eigen::Map<Eigen::VectorXd> dx(N_VGetArrayPointer(ydot), 2 * n);
  Eigen::VectorXd qdd(n);
  ForwardDynamics(*p->model, *p->data, x.head(n), x.tail(n), Eigen::VectorXd::Zero(n), p->m_l, qdd);
  dx.head(n) = x.tail(n);
  dx.tail(n) = qdd;
  return 0;
}

TEST(Dynamics, EnergyIsConservedUnderZeroTorqueWithCvodes) {
  std::mt19937 rng(29);
  for (const Case& c : Catalogue()) {
    DynamicsData data(c.model);
    const int n = c.model.dof();
    const RandomState s = Draw(c.model, rng);
    EnergyProblem problem{&c.model, &data, s.m_l};
    SUNContext context;
    ASSERT_EQ(SUNContext_Create(nullptr, &context), 0);
    N_Vector y = N_VNew_Serial(2 * n, context);
    Eigen::Map<Eigen::VectorXd> x(N_VGetArrayPointer(y), 2 * n);
    x.head(n) = s.q;
    x.tail(n) = 0.5 * s.qd;
    const double e0 = MechanicalEnergy(c.model, data, x.head(n), x.tail(n), s.m_l);
    void* cvode = CVodeCreate(CV_BDF, context);
    ASSERT_EQ(CVodeInit(cvode, ZeroTorqueRhs, 0.0, y), CV_SUCCESS);
    ASSERT_EQ(CVodeSStolerances(cvode, 1e-12, 1e-12), CV_SUCCESS);
    SUNMatrix A = SUNDenseMatrix(2 * n, 2 * n, context);
    SUNLinearSolver solver = SUNLinSol_Dense(y, A, context);
    ASSERT_EQ(CVodeSetLinearSolver(cvode, solver, A), CV_SUCCESS);
    ASSERT_EQ(CVodeSetUserData(cvode, &problem), CV_SUCCESS);
    CVodeSetMaxNumSteps(cvode, 200000);
    double t = 0.0;
    ASSERT_EQ(CVode(cvode, 1.0, y, &t, CV_NORMAL), CV_SUCCESS) << c.name;
    const double e1 = MechanicalEnergy(c.model, data, x.head(n), x.tail(n), s.m_l);
    // Relative to the energy's scale (the kinetic plus the potential swing).
    const double scale = std::max(std::abs(e0), 1.0);
    EXPECT_LT(std::abs(e1 - e0) / scale, 1e-8) << c.name << " e0 " << e0 << " e1 " << e1;
    CVodeFree(&cvode);
    SUNLinSolFree(solver);
    SUNMatDestroy(A);
    N_VDestroy(y);
    SUNContext_Free(&context);
  }
}

// The velocity terms of Newton-Euler against Lagrange: C(q, q') q' = sum_jk (dM_ij/dq_k -
// dM_jk/dq_i / 2) q'_j q'_k, with dM/dq by central differences of the mass matrix. Energy
// conservation cannot see a wrong gyroscopic moment (w x I w does no work); this can.
TEST(Dynamics, VelocityTermsAreTheChristoffelSymbolsOfTheMassMatrix) {
  std::mt19937 rng(41);
  for (const Case& c : Catalogue()) {
    DynamicsData data(c.model);
    const int n = c.model.dof();
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
    for (int trial = 0; trial < 5; ++trial) {
      const RandomState s = Draw(c.model, rng);
      std::vector<Eigen::MatrixXd> dM(n, Eigen::MatrixXd(n, n));
      const double h = 1e-6;
      for (int k = 0; k < n; ++k) {
        Eigen::VectorXd plus = s.q, minus = s.q;
        plus[k] += h;
        minus[k] -= h;
        Eigen::MatrixXd Mp(n, n), Mm(n, n);
        MassMatrix(c.model, data, plus, s.m_l, Mp);
        MassMatrix(c.model, data, minus, s.m_l, Mm);
        dM[k] = (Mp - Mm) / (2.0 * h);
      }
      Eigen::VectorXd expected = Eigen::VectorXd::Zero(n);
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
          for (int k = 0; k < n; ++k) {
            expected[i] += (dM[k](i, j) - 0.5 * dM[i](j, k)) * s.qd[j] * s.qd[k];
          }
        }
      }
      Eigen::VectorXd with_velocity(n), gravity_only(n);
      InverseDynamics(c.model, data, s.q, s.qd, zero, s.m_l, with_velocity);
      InverseDynamics(c.model, data, s.q, zero, zero, s.m_l, gravity_only);
      EXPECT_LT(RelativeError(with_velocity - gravity_only, expected), 1e-7) << c.name;
    }
  }
}

// A rigid payload whose centre is the tool point and whose inertia is zero is the point mass,
// to the bit, on every model of the catalogue.
TEST(Dynamics, ARigidPayloadReducedToAPointIsThePointMassExactly) {
  std::mt19937 rng(31);
  for (const Case& c : Catalogue()) {
    if (!c.model.tool.payload.IsPointAtTool()) continue;
    Model rigid = c.model;
    // A centre 1e-300 m off the tool point takes the rigid-body branch yet moves nothing.
    rigid.tool.payload.com_offset_m = {0.0, 0.0, 1e-300};
    ASSERT_FALSE(rigid.tool.payload.IsPointAtTool());
    DynamicsData point_data(c.model), rigid_data(rigid);
    const int n = c.model.dof();
    for (int trial = 0; trial < 5; ++trial) {
      const RandomState s = Draw(c.model, rng);
      Eigen::VectorXd a0(n), ap(n), b0(n), bp(n);
      InverseDynamicsSplit(c.model, point_data, s.q, s.qd, s.qdd, a0, ap);
      InverseDynamicsSplit(rigid, rigid_data, s.q, s.qd, s.qdd, b0, bp);
      EXPECT_LT(RelativeError(b0, a0), 1e-15) << c.name;
      EXPECT_LT(RelativeError(bp, ap), 1e-15) << c.name;
      if (c.model.support) {
        const ZmpTerms za = ComputeZmp(c.model, point_data, s.q, s.qd, s.qdd);
        const ZmpTerms zb = ComputeZmp(rigid, rigid_data, s.q, s.qd, s.qdd);
        EXPECT_NEAR(zb.numerator_p, za.numerator_p, 1e-12 * std::max(1.0, std::abs(za.numerator_p)));
        EXPECT_NEAR(zb.denominator_p, za.denominator_p, 1e-12 * std::max(1.0, std::abs(za.denominator_p)));
      }
    }
  }
}

// An offset rigid payload on a one-joint pendulum, written out by hand. The joint turns the
// link from +x towards +z (about -y); the payload's centre is r = (L + c_x, c_y, c_z) in the
// link's frame, so per kg
//   tau_p = (r_x^2 + r_z^2 + J_yy) q'' + g (r_x cos q - r_z sin q)
// (products of inertia and c_y give moments about other axes, not about the joint), and with
// x, z its world position, a its acceleration plus g along z, the ZMP numerator per kg is
//   a_z x - a_x (z - ground) + J_yy q''   and the denominator a_z.
TEST(Dynamics, AnOffsetRigidPayloadOnAPendulumMatchesItsClosedForm) {
  Model model = OneLinkOnAFoot(0.08, 0.01);
  model.tool.tip_mass_kg = 0.25;
  model.tool.payload = TurnedBox();
  model.bodies[0].armature_kgm2 = 0.03;
  DynamicsData data(model);
  const double L = 0.2, g = 9.81;
  const Eigen::Vector3d r = Eigen::Vector3d(L, 0.0, 0.0) + model.tool.payload.com_offset_m;
  const double J_yy = model.tool.payload.inertia_per_kg_m2(1, 1);
  std::mt19937 rng(37);
  std::uniform_real_distribution<double> angle(-3.0, 3.0), rate(-4.0, 4.0);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q(1), qd(1), qdd(1), tau_0(1), tau_p(1);
    q << angle(rng);
    qd << rate(rng);
    qdd << 5.0 * rate(rng);
    InverseDynamicsSplit(model, data, q, qd, qdd, tau_0, tau_p);
    const double c = std::cos(q[0]), s = std::sin(q[0]);
    const double expected = (r.x() * r.x() + r.z() * r.z() + J_yy) * qdd[0] +
                            g * (r.x() * c - r.z() * s);
    EXPECT_NEAR(tau_p[0], expected, 1e-12 * std::max(1.0, std::abs(expected)));
    // Without the payload: the link (2 kg, COM 0.08 m, 0.01 kg m^2), the 0.25 kg tip at L and the
    // drive's reflected inertia 0.03 kg m^2.
    const double unloaded = (0.01 + 2.0 * 0.08 * 0.08 + 0.25 * L * L + 0.03) * qdd[0] +
                            g * (2.0 * 0.08 + 0.25 * L) * c;
    EXPECT_NEAR(tau_0[0], unloaded, 1e-12 * std::max(1.0, std::abs(unloaded)));

    const double x = 0.0 + r.x() * c - r.z() * s, z = 0.5 + r.x() * s + r.z() * c;
    const double a_x = -(z - 0.5) * qdd[0] - x * qd[0] * qd[0];
    const double a_z = x * qdd[0] - (z - 0.5) * qd[0] * qd[0] + g;
    const ZmpTerms zmp = ComputeZmp(model, data, q, qd, qdd);
    const double numerator = a_z * x - a_x * z + J_yy * qdd[0];
    EXPECT_NEAR(zmp.numerator_p, numerator, 1e-12 * std::max(1.0, std::abs(numerator)));
    EXPECT_NEAR(zmp.denominator_p, a_z, 1e-12 * std::max(1.0, std::abs(a_z)));
  }
}

}  // namespace
}  // namespace dlcc::engine
