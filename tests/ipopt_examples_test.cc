// The ILP (ilp.h) against Ipopt on the same discrete problem (ipopt_crosscheck.h), on the shipped
// examples: Ipopt from the ILP's own start and from the ILP's optimum reaches the same m_l.
#include "engine/nlp/ipopt_crosscheck.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "engine/dynamics/dynamics.h"
#include "engine/given_path/given_path.h"
#include "engine/ilp/ilp.h"
#include "engine/ilp/starts.h"
#include "jobs/job.h"
#include "tests/support/example_jobs.h"

namespace dlcc {
namespace {

namespace fs = std::filesystem;

constexpr int kIntervals = 40;
// Relative difference of m_l between Ipopt and the ILP. The ILP stops at a scaled defect of 1e-8
// (solver.tolerance), Ipopt at its tol 1e-9 (ipopt_crosscheck.h); the README shows 1.96e-9 on
// biped10's line (measured 2026-12-20: arm2 1.6e-10, biped10 1.96e-9, cold and warm). 5e-9 is
// the README's figure with a factor 2.5 for the ILP's defect tolerance, and far below anything
// a different optimum gives (the next local optimum of these problems is 1e-3 or more away).
constexpr double kAgreement = 5e-9;

jobs::Job Load(const std::string& name) { return testing_support::LoadExample(name); }

// The ILP's options and start as the optimal study builds them (optimal_study.cc): the static
// bound of Eq. (34) from the end configurations, the given path as the start.
struct Problem {
  jobs::Job job;
  engine::IlpOptions ilp;
  engine::DiscreteTrajectory start;
};

Problem Prepare(const std::string& name) {
  Problem problem{Load(name), {}, {}};
  const jobs::Job& job = problem.job;
  const engine::GivenPathResult given =
      engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
  if (job.constraints.torque_speed) {
    engine::DiscreteTrajectory ends;
    engine::StartSpec line;
    line.kind = engine::StartKind::kJointLine;
    EXPECT_FALSE(engine::MakeStart(job.model, job.task, line, 2, 0.0, &ends));
    engine::DynamicsData data(job.model);
    problem.ilp.static_bound_kg = std::min(engine::StaticCapacity(job.model, data, ends.q.front(), 0.0),
                                           engine::StaticCapacity(job.model, data, ends.q.back(), job.task.duration_s));
  }
  engine::StartSpec spec;
  spec.kind = engine::StartKind::kGivenPath;
  spec.label = "given_path";
  const auto failure =
      engine::MakeStart(job.model, job.task, spec, kIntervals, given.dlcc_kg, &problem.start);
  EXPECT_FALSE(failure) << failure->message;
  std::printf("%s: DLCC I %.9f kg, static bound %.9f kg\n", name.c_str(), given.dlcc_kg,
              problem.ilp.static_bound_kg.value_or(-1.0));
  return problem;
}

double Relative(double a, double b) { return std::abs(a - b) / std::max(1e-12, std::abs(b)); }

class IpoptCrosscheck : public testing::TestWithParam<std::string> {};

TEST_P(IpoptCrosscheck, ColdAndWarmAgreeWithTheIlp) {
  const Problem problem = Prepare(GetParam());
  const jobs::Job& job = problem.job;
  const engine::IlpResult ilp =
      engine::SolveIlp(job.model, job.constraints, problem.ilp, problem.start);
  ASSERT_EQ(ilp.status, engine::IlpStatus::kConverged) << ilp.message;
  const double reference = ilp.trajectory.m_l;
  std::printf("%s ILP:         %.12f kg, %d LPs (%s), %.3f s, violation %.3g\n",
              GetParam().c_str(), reference, ilp.iterations, ilp.stopped_by.c_str(), ilp.time_s,
              ilp.max_violation);

  const engine::IpoptResult cold =
      engine::SolveWithIpopt(job.model, job.constraints, problem.ilp, problem.start);
  const engine::IpoptResult warm =
      engine::SolveWithIpopt(job.model, job.constraints, problem.ilp, ilp.trajectory);
  for (const auto* run : {&cold, &warm}) {
    const char* label = run == &cold ? "cold" : "warm";
    std::printf("%s Ipopt %s:  %.12f kg, rel. diff %.3g, %d iterations, %.3f s, %s\n",
                GetParam().c_str(), label, run->dlcc_kg, Relative(run->dlcc_kg, reference),
                run->iterations, run->time_s, run->message.c_str());
    EXPECT_TRUE(run->converged()) << label << ": " << run->message;  // Ipopt's own tol, not "acceptable"
    EXPECT_EQ(run->status, engine::IpoptStatus::kConverged) << label;
    EXPECT_LE(Relative(run->dlcc_kg, reference), kAgreement) << label << ": " << run->message;
    // Ipopt's trajectory on the discrete model, checked by CheckDiscrete (unscaled): Ipopt stops
    // at tol 1e-9 on its scaled rows; measured values are printed.
    const engine::DiscreteCheck check =
        engine::CheckDiscrete(job.model, job.constraints, run->trajectory);
    std::printf("%s Ipopt %s: discrete defect %.2g, largest violation %.2g (%s)\n", GetParam().c_str(), label,
                check.defect, check.max_violation, check.where.c_str());
    EXPECT_LE(check.max_violation, 1e-7) << label << ": " << check.where;
    EXPECT_LE(check.defect, 1e-7) << label;
  }
}

INSTANTIATE_TEST_SUITE_P(Examples, IpoptCrosscheck,
                         testing::Values("arm2-line.json", "biped10-line.json"),
                         [](const auto& info) {
                           std::string name = info.param.substr(0, info.param.size() - 5);
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

// Ipopt 3.11 with MUMPS crashes when two solves overlap; SolveWithIpopt serialises them, so
// concurrent calls finish and agree.
TEST(IpoptCrosscheckThreads, ConcurrentCallsAreSerialised) {
  const Problem problem = Prepare("arm2-line.json");
  const jobs::Job& job = problem.job;
  engine::IpoptResult a, b;
  std::thread other([&] {
    a = engine::SolveWithIpopt(job.model, job.constraints, problem.ilp, problem.start);
  });
  b = engine::SolveWithIpopt(job.model, job.constraints, problem.ilp, problem.start);
  other.join();
  EXPECT_TRUE(a.converged()) << a.message;
  EXPECT_TRUE(b.converged()) << b.message;
  EXPECT_EQ(a.dlcc_kg, b.dlcc_kg);
}

TEST(IpoptCrosscheckOptions, InvalidOptionsAreReportedNotRun) {
  const Problem problem = Prepare("arm2-line.json");
  engine::IpoptOptions options;
  options.tolerance = 0.0;
  const engine::IpoptResult result = engine::SolveWithIpopt(
      problem.job.model, problem.job.constraints, problem.ilp, problem.start, options);
  EXPECT_EQ(result.status, engine::IpoptStatus::kInvalidOptions);
  EXPECT_FALSE(result.converged());
  EXPECT_EQ(result.iterations, 0);
}

}  // namespace
}  // namespace dlcc
