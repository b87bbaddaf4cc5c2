// The row families (rows.h) against independent evaluations: the ZMP rows' linearisation against
// central differences of their own values through the nonlinear forward dynamics; the torque-speed
// rows' three forms (excess, the LP's load, the given path's affine form) agreeing; and the series
// a result reports (series.h) consistent with the rows it is plotted against.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "engine/dynamics/dynamics.h"
#include "engine/model/builders.h"
#include "engine/problem/rows.h"
#include "engine/problem/series.h"

namespace dlcc::engine {
namespace {

Model Biped() {
  std::optional<Model> model = BuildPreset("biped10");
  EXPECT_TRUE(model.has_value());
  EXPECT_TRUE(model->support.has_value());
  return *model;
}

// A state, torque and payload away from rest and from any symmetry.
struct Point {
  Eigen::VectorXd q, qd, tau;
  double m_l = 1.7;
};
Point Somewhere(const Model& model) {
  const int n = model.dof();
  Point p;
  p.q = Eigen::VectorXd::LinSpaced(n, 0.15, -0.35);
  p.qd = Eigen::VectorXd::LinSpaced(n, -0.8, 0.6);
  p.tau = Eigen::VectorXd::LinSpaced(n, 3.0, -2.0);
  return p;
}

// The value of one ZMP side at (X, tau, m_l), with q'' = f there: what Linearize differentiates.
double ZmpSideValue(const Model& model, const ZmpRows& rows, const Eigen::VectorXd& x, const Eigen::VectorXd& tau,
                    double m_l, int side) {
  const int n = model.dof();
  DynamicsData data(model);
  Eigen::VectorXd qdd(n);
  ForwardDynamics(model, data, x.head(n), x.tail(n), tau, m_l, qdd);
  return rows.Excess(ComputeZmp(model, data, x.head(n), x.tail(n), qdd), m_l)[side];
}

TEST(ZmpRows, LinearizationMatchesCentralDifferencesOfTheRowThroughTheDynamics) {
  const Model model = Biped();
  const int n = model.dof();
  DynamicsData data(model);
  const ZmpRows rows(model, data);
  const Point p = Somewhere(model);
  ForwardDynamicsJacobians f(n);
  ForwardDynamicsDerivatives(model, data, p.q, p.qd, p.tau, p.m_l, &f);
  ZmpDerivatives z;
  ComputeZmpDerivatives(model, data, p.q, p.qd, f.qdd, &z);
  Eigen::VectorXd x(2 * n);
  x << p.q, p.qd;
  for (int side = 0; side < 2; ++side) {
    Linearized row;
    rows.Linearize(z, f, p.m_l, side, &row);
    EXPECT_NEAR(row.value, ZmpSideValue(model, rows, x, p.tau, p.m_l, side), 1e-14);
    constexpr double h = 1e-6;
    // Central differences are accurate to O(h^2) times the third derivative, about 1e-10 here;
    // a wrong chain-rule term would be off by the size of the term, O(1e-2) and more.
    for (int k = 0; k < 2 * n; ++k) {
      Eigen::VectorXd plus = x, minus = x;
      plus[k] += h;
      minus[k] -= h;
      const double fd = (ZmpSideValue(model, rows, plus, p.tau, p.m_l, side) -
                         ZmpSideValue(model, rows, minus, p.tau, p.m_l, side)) / (2 * h);
      EXPECT_NEAR(row.d_x[k], fd, 1e-7 * std::max(1.0, std::abs(fd))) << "side " << side << " state " << k;
    }
    for (int k = 0; k < n; ++k) {
      Eigen::VectorXd plus = p.tau, minus = p.tau;
      plus[k] += h;
      minus[k] -= h;
      const double fd = (ZmpSideValue(model, rows, x, plus, p.m_l, side) -
                         ZmpSideValue(model, rows, x, minus, p.m_l, side)) / (2 * h);
      EXPECT_NEAR(row.d_tau[k], fd, 1e-7 * std::max(1.0, std::abs(fd))) << "side " << side << " torque " << k;
    }
    const double fd = (ZmpSideValue(model, rows, x, p.tau, p.m_l + h, side) -
                       ZmpSideValue(model, rows, x, p.tau, p.m_l - h, side)) / (2 * h);
    EXPECT_NEAR(row.d_m, fd, 1e-7 * std::max(1.0, std::abs(fd))) << "side " << side << " payload";
  }
}

TEST(ZmpRows, AffineFormOverTheWeightIsTheExcess) {
  const Model model = Biped();
  DynamicsData data(model);
  const ZmpRows rows(model, data);
  const Point p = Somewhere(model);
  Eigen::VectorXd qdd(model.dof());
  ForwardDynamics(model, data, p.q, p.qd, p.tau, p.m_l, qdd);
  const ZmpTerms z = ComputeZmp(model, data, p.q, p.qd, qdd);
  for (int side = 0; side < 2; ++side) {
    const std::array<double, 2> affine = ZmpRows::AffineInPayload(z, side);
    EXPECT_NEAR((affine[0] + p.m_l * affine[1]) / rows.weight(), rows.Excess(z, p.m_l)[side], 1e-13);
  }
  // The two sides sum to (lower - upper) D / W: their sum is positive exactly where D < 0.
  const std::array<double, 2> e = rows.Excess(z, p.m_l);
  EXPECT_NEAR(e[0] + e[1], -rows.Size() * z.D(p.m_l) / rows.weight(), 1e-12);
}

TEST(TorqueSpeedRows, ExcessLoadAndAffineFormsAreOneRow) {
  const Motor motor{12.0, 6.5};
  for (const double qd : {-7.0, -1.0, 0.0, 2.5, 8.0}) {
    for (const double tau : {-20.0, -12.0, 0.0, 5.0, 14.0}) {
      const std::array<double, 2> excess = TorqueSpeedRows::Excess(motor, tau, qd);
      const double load = TorqueSpeedRows::Load(motor, tau, qd);
      EXPECT_NEAR(excess[0], load - motor.stall_torque_Nm, 1e-12);
      EXPECT_NEAR(excess[1], -motor.stall_torque_Nm - load, 1e-12);
      // Split as tau = tau_0 + m_l tau_p with m_l = 2: a + m_l b - c is the excess.
      const auto affine = TorqueSpeedRows::AffineInPayload(motor, tau - 2.0 * 1.5, 1.5, qd);
      for (int side = 0; side < 2; ++side) {
        EXPECT_NEAR(affine[side][0] + 2.0 * affine[side][1] - affine[side][2], excess[side], 1e-12);
      }
      const Linearized linear = TorqueSpeedRows::LinearizeLoad(motor, 0, 1, tau, qd);
      EXPECT_EQ(linear.value, load);
      EXPECT_EQ(linear.d_tau[0], 1.0);
      EXPECT_EQ(linear.d_x[1], motor.Slope());
      EXPECT_EQ(linear.d_x[0], 0.0);
    }
  }
}

// A short biped trajectory that moves fast enough for the ZMP to leave the foot somewhere.
DiscreteTrajectory Swing(const Model& model, double amplitude) {
  const int n = model.dof(), m = 20;
  DiscreteTrajectory t;
  t.duration_s = 0.6;
  t.m_l = 0.5;
  for (int j = 0; j <= m; ++j) {
    const double s = static_cast<double>(j) / m;
    t.q.push_back(Eigen::VectorXd::Constant(n, amplitude * std::sin(M_PI * s)));
    t.qd.push_back(Eigen::VectorXd::Constant(n, amplitude * M_PI / t.duration_s * std::cos(M_PI * s)));
    if (j < m) t.tau.push_back(Eigen::VectorXd::Constant(n, amplitude * 40.0 * std::cos(2 * M_PI * s)));
  }
  return t;
}

TEST(SampleTrajectory, ZmpSeriesAgreesWithTheRowsItIsPlottedAgainst) {
  const Model model = Biped();
  DynamicsData data(model);
  const ZmpRows rows(model, data);
  int pulling = 0, outside = 0, inside = 0;
  for (const double amplitude : {0.05, 0.4, 1.5}) {
    const DiscreteTrajectory t = Swing(model, amplitude);
    const TrajectorySeries s = SampleTrajectory(model, t);
    ASSERT_EQ(s.zmp_x_m.size(), static_cast<size_t>(t.intervals()));
    ASSERT_EQ(s.qddd.size(), static_cast<size_t>(t.intervals()));
    EXPECT_EQ(s.zmp_lower_m, model.support->LowerX());
    EXPECT_EQ(s.zmp_upper_m, model.support->UpperX());
    for (int j = 0; j < t.intervals(); ++j) {
      const ZmpTerms z = ComputeZmp(model, data, t.q[j], t.qd[j], s.qdd[j]);
      const std::array<double, 2> e = rows.Excess(z, t.m_l);
      EXPECT_DOUBLE_EQ(s.ground_force_N[j], z.D(t.m_l));
      if (s.ground_force_N[j] <= 0.0) {
        EXPECT_TRUE(std::isnan(s.zmp_x_m[j]));
        EXPECT_GT(std::max(e[0], e[1]), 0.0) << "a foot that pulls violates the undivided rows";
        ++pulling;
        continue;
      }
      // Where the ground pushes, the plotted point is off the foot exactly where a row is violated.
      const bool off = s.zmp_x_m[j] > s.zmp_upper_m || s.zmp_x_m[j] < s.zmp_lower_m;
      EXPECT_EQ(off, std::max(e[0], e[1]) > 0.0) << "node " << j << " x " << s.zmp_x_m[j];
      ++(off ? outside : inside);
    }
  }
  // The cases above must all occur, or the test checks less than it says.
  EXPECT_GT(inside, 0);
  EXPECT_GT(outside, 0);
  EXPECT_GT(pulling, 0);
}

}  // namespace
}  // namespace dlcc::engine
