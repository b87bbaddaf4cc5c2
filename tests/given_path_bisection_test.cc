// DLCC on a given path against an independent computation: a brute-force bisection on the
// payload with a direct constraint check (full inverse dynamics at the trial payload, the ZMP
// quotient itself) on a 20x finer time grid than the solver's, for every valid example.
// The certificate must name the constraint that the bisection finds binding.
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "engine/dynamics/dynamics.h"
#include "engine/given_path/given_path.h"
#include "engine/path/joint_trajectory.h"
#include "jobs/job.h"

namespace dlcc {
namespace {

namespace fs = std::filesystem;
using engine::ConstraintKind;

struct Violation {
  ConstraintKind constraint;
  int joint;
  engine::Side side;
};

// The first violated constraint at payload m, or none.
std::optional<Violation> Check(const jobs::Job& job, engine::DynamicsData& data,
                               const std::vector<engine::JointState>& states, double m) {
  const engine::Model& model = job.model;
  const int n = model.dof();
  Eigen::VectorXd tau(n);
  for (const engine::JointState& s : states) {
    data.SetTime(model, s.t_s);  // where driven joints (robot.motions) are then
    if (job.constraints.torque_speed) {
      engine::InverseDynamics(model, data, s.q, s.qd, s.qdd, m, tau);
      for (int j = 0; j < n; ++j) {
        if (tau[j] > model.motors[j].UpperTorque(s.qd[j])) {
          return Violation{ConstraintKind::kTorqueSpeed, j, engine::Side::kUpper};
        }
        if (tau[j] < model.motors[j].LowerTorque(s.qd[j])) {
          return Violation{ConstraintKind::kTorqueSpeed, j, engine::Side::kLower};
        }
      }
    }
    if (job.constraints.zmp) {
      const double x = engine::ComputeZmp(model, data, s.q, s.qd, s.qdd).X(m);
      // The extent of the support phase the time falls in (robot.support_phases), else the foot's.
      if (x > model.support->UpperX(s.t_s)) return Violation{ConstraintKind::kZmp, -1, engine::Side::kUpper};
      if (x < model.support->LowerX(s.t_s)) return Violation{ConstraintKind::kZmp, -1, engine::Side::kLower};
    }
  }
  return std::nullopt;
}

TEST(GivenPath, MatchesBruteForceBisectionOnEveryExample) {
  int checked = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(DLCC_EXAMPLES_DIR) / "valid")) {
    std::ifstream file(entry.path());
    std::ostringstream text;
    text << file.rdbuf();
    jobs::DecodeResult decoded = jobs::DecodeJobText(text.str());
    ASSERT_TRUE(decoded.job) << entry.path();
    const jobs::Job& job = *decoded.job;
    const engine::GivenPathResult result =
        engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
    ASSERT_EQ(result.status, engine::GivenPathResult::Status::kOk) << entry.path() << result.message;

    engine::JointTrajectory trajectory(job.model, job.task);
    std::vector<engine::JointState> states;
    ASSERT_FALSE(trajectory.Sample(20 * (job.given_path.samples - 1) + 1, &states));
    engine::DynamicsData data(job.model);
    ASSERT_FALSE(Check(job, data, states, 0.0)) << entry.path();
    double lo = 0.0, hi = 1.0;
    while (!Check(job, data, states, hi)) hi *= 2.0;
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      (Check(job, data, states, mid) ? hi : lo) = mid;
    }
    // The bisection sees the rows at 20x the samples only, the solver refines the binding one
    // between samples by golden section: the two differ by the sampling of a smooth minimum,
    // (dt/20)^2 times its curvature, below 1e-6 relative on every example.
    EXPECT_NEAR(result.dlcc_kg, lo, 1e-6 * lo) << entry.path().filename();
    // 10x that tolerance above the bisection's payload some row must fail: the one certified.
    const auto binding = Check(job, data, states, lo * (1.0 + 1e-5));
    ASSERT_TRUE(binding);
    EXPECT_EQ(binding->constraint, result.limited_by.constraint) << entry.path().filename();
    EXPECT_EQ(binding->joint, result.limited_by.joint) << entry.path().filename();
    EXPECT_EQ(binding->side, result.limited_by.side) << entry.path().filename();
    ++checked;
  }
  EXPECT_GE(checked, 8);
}

TEST(GivenPath, InfeasibleTrajectorySaysWhereAndWhy) {
  // Too fast for the motors: 1.5 rad in 0.05 s.
  const std::string text = R"({"schema": "dlcc.job/1", "robot": {"preset": "arm2"},
    "task": {"path": {"type": "joint", "points_rad": [[0.0, 1.0], [1.5, 1.0]]},
             "time_law": "cubic", "duration_s": 0.05}})";
  jobs::DecodeResult decoded = jobs::DecodeJobText(text);
  ASSERT_TRUE(decoded.job);
  const jobs::Job& job = *decoded.job;
  const auto result = engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
  EXPECT_EQ(result.status, engine::GivenPathResult::Status::kInfeasibleWithoutPayload);
  EXPECT_EQ(result.dlcc_kg, 0.0);
  EXPECT_EQ(result.limited_by.constraint, ConstraintKind::kTorqueSpeed);
  EXPECT_NE(result.message.find("without payload"), std::string::npos) << result.message;
}

TEST(GivenPath, JerkLimitIsPassFail) {
  const std::string text = R"({"schema": "dlcc.job/1", "robot": {"preset": "arm2"},
    "task": {"path": {"type": "joint", "points_rad": [[0.0, 1.0], [1.0, 1.2]]},
             "time_law": "cubic", "duration_s": 1.0},
    "constraints": {"jerk_max_rad_s3": 5.0}})";
  jobs::DecodeResult decoded = jobs::DecodeJobText(text);
  ASSERT_TRUE(decoded.job);
  const jobs::Job& job = *decoded.job;
  const auto result = engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
  // Cubic law: |q'''| = 12 * 1.0 rad / 1 s^3 = 12 > 5 on joint 1.
  EXPECT_FALSE(result.jerk_ok);
  EXPECT_NEAR(*result.worst_jerk_margin_rad_s3, 5.0 - 12.0, 1e-6);
  EXPECT_EQ(result.status, engine::GivenPathResult::Status::kInfeasibleWithoutPayload);
  EXPECT_EQ(result.limited_by.constraint, ConstraintKind::kJerk);
  EXPECT_EQ(result.limited_by.joint, 0);
}

TEST(GivenPath, TorqueOnlyIsNotBelowAllConstraints) {
  for (const char* name : {"biped10-line.json", "biped10-circle.json"}) {
    std::ifstream file(fs::path(DLCC_EXAMPLES_DIR) / "valid" / name);
    std::ostringstream text;
    text << file.rdbuf();
    jobs::DecodeResult decoded = jobs::DecodeJobText(text.str());
    ASSERT_TRUE(decoded.job);
    const jobs::Job& job = *decoded.job;
    const auto result = engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
    ASSERT_TRUE(result.torque_only_dlcc_kg);
    EXPECT_GE(*result.torque_only_dlcc_kg, result.dlcc_kg);
    EXPECT_GT(*result.static_capacity_kg, 0.0);
  }
}

}  // namespace
}  // namespace dlcc
