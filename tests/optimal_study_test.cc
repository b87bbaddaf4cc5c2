// DLCC on the optimal trajectory on the shipped examples: every start converges, the default
// starts agree, DLCC II >= DLCC I, the constraints hold on the discrete model, and CLP and GLPK
// reach the same optimum.
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "engine/given_path/given_path.h"
#include "engine/problem/series.h"
#include "engine/study/optimal_study.h"
#include "engine/study/study_summary.h"
#include "jobs/job.h"
#include "tests/support/example_jobs.h"

namespace dlcc {
namespace {

namespace fs = std::filesystem;

jobs::Job Load(const std::string& name) { return testing_support::LoadExample(name); }

struct Solved {
  engine::GivenPathResult given;
  engine::OptimalStudyResult study;
};

// The job's own study options without the Ipopt cross-check, and its study on one thread.
engine::OptimalStudyOptions WithoutIpopt(const jobs::Job& job) {
  engine::OptimalStudyOptions options = job.optimal;
  options.ipopt_crosscheck = false;
  return options;
}
engine::OptimalStudyResult StudyOf(const jobs::Job& job, const engine::OptimalStudyOptions& options) {
  const engine::GivenPathResult given =
      engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
  return engine::RunOptimalStudy(job.model, job.task, job.constraints, options, given.dlcc_kg,
                                 engine::ThreadExecutor(1));
}

Solved Solve(const jobs::Job& job, engine::LpBackend backend,
             engine::Assembly assembly = engine::Assembly::kSparse) {
  Solved run;
  run.given = engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
  engine::OptimalStudyOptions options;
  options.ilp.lp = backend;
  options.ilp.assembly = assembly;
  const bool reference = backend == engine::LpBackend::kClp && assembly == engine::Assembly::kSparse;
  options.ipopt_crosscheck = reference;
  options.refine = reference;
  options.verify = reference;
  run.study = engine::RunOptimalStudy(job.model, job.task, job.constraints, options,
                                      run.given.dlcc_kg, engine::ThreadExecutor(2));
  return run;
}

// The mesh study on arm2's line task: the mesh equal to the study's own reproduces its numbers
// exactly, every mesh's refinement reaches the tolerance, and both the Euler overstatement and
// the change of the refined DLCC shrink as the mesh is refined.
// Where the optimum is not a vertex of the linearised constraints (biped10's line task at 20 set
// points: the ZMP rows active on few intervals), the paper's pure ILP crawls at the pace of its
// trust radius (28 to 50 LPs, one start at the iteration limit, measured 2026-12-19) and stops on
// a stationary payload 4e-7 short of the optimum; SLQP's QP steps on the LP's working set (with
// their second-order corrections) converge within the 30 LPs that issue 16 asks for (measured
// 2026-12-20 with the undivided ZMP rows: 18, 17, 18 and 21), quadratically at the end, every
// start to the same payload within 1e-9, with a first-order certificate (the trust box's
// multipliers below solver.kkt_tolerance), and no lower than any pure-ILP start.
TEST(Slqp, ConvergesInFewLpsWhereThePaperIlpCrawls) {
  jobs::Job job = Load("biped10-line.json");
  engine::OptimalStudyOptions options = job.optimal;
  options.intervals = 20;
  options.verify = options.refine = options.ipopt_crosscheck = false;
  const engine::GivenPathResult given = engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
  options.ilp.method = engine::IlpMethod::kSlp;
  const engine::OptimalStudyResult slp = engine::RunOptimalStudy(
      job.model, job.task, job.constraints, options, given.dlcc_kg, engine::ThreadExecutor(2));
  options.ilp.method = engine::IlpMethod::kSlqp;
  const engine::OptimalStudyResult slqp = engine::RunOptimalStudy(
      job.model, job.task, job.constraints, options, given.dlcc_kg, engine::ThreadExecutor(2));
  ASSERT_GE(slqp.best, 0);
  const double best = slqp.agreement.best_kg;
  int slp_most = 0, slqp_most = 0;
  for (const engine::StartOutcome& s : slp.starts) {
    slp_most = std::max(slp_most, s.result.iterations);
    if (s.result.status == engine::IlpStatus::kConverged) EXPECT_LE(s.result.trajectory.m_l, best * (1.0 + 1e-9));
  }
  for (const engine::StartOutcome& s : slqp.starts) {
    SCOPED_TRACE(s.spec.label);
    ASSERT_EQ(s.result.status, engine::IlpStatus::kConverged) << s.result.message;
    EXPECT_LE(s.result.iterations, 30);
    // The solver's own gates (solver.tolerance 1e-8 on the defect, solver.kkt_tolerance 1e-6):
    // starts that stop at them agree to about the defect's size (6.5e-11 relative measured).
    EXPECT_NEAR(s.result.trajectory.m_l, best, 1e-9 * best);
    EXPECT_LE(s.result.kkt_residual, options.ilp.kkt_tolerance);
    int second_order = 0;
    for (const engine::IlpIteration& it : s.result.history) second_order += it.second_order ? 1 : 0;
    EXPECT_GE(second_order, 3);
    slqp_most = std::max(slqp_most, s.result.iterations);
    std::printf("SLQP start %s: %d LPs\n", s.spec.label.c_str(), s.result.iterations);
  }
  EXPECT_EQ(slqp.agreement.agreeing, 4);
  EXPECT_LT(2 * slqp_most, slp_most) << "SLQP " << slqp_most << " LPs at most, the pure ILP " << slp_most;
  std::printf("biped10 line, m = 20: SLQP %d LPs at most, the pure ILP %d; %.12f kg\n", slqp_most, slp_most, best);
}

// The summary's rules on one real study (arm2's line task) and the same study with its refined
// optimum's verification failed by hand: a refinement whose ILP converged but whose continuous
// optimum misses the tolerance is "tolerance_not_reached", never "converged"; an unverified
// optimum is never the headline (the given path's DLCC I is, labelled so), and the text names
// the failing constraint after the user's path.
TEST(StudySummary, AnUnverifiedRefinedOptimumIsNeverTheHeadline) {
  const jobs::Job job = Load("arm2-line.json");
  engine::OptimalStudyOptions options = job.optimal;
  options.ipopt_crosscheck = false;
  const engine::GivenPathResult given = engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
  engine::OptimalStudyResult study = engine::RunOptimalStudy(job.model, job.task, job.constraints, options,
                                                             given.dlcc_kg, engine::ThreadExecutor(2));
  ASSERT_TRUE(study.refined && study.refined->verification);
  ASSERT_TRUE(study.refined->verification->verified()) << study.refined->verification->message;
  EXPECT_STREQ(engine::RefinedStatus(*study.refined), "converged");
  const engine::StudySummary verified = engine::Summarize(job.model, given, &study);
  EXPECT_EQ(verified.headline_kind, engine::HeadlineKind::kRefined);
  EXPECT_DOUBLE_EQ(verified.headline_kg, study.refined->result.trajectory.m_l);
  EXPECT_EQ(verified.text.rfind("On your path: 3.1442 kg (limited by torque_speed lower joint2", 0), 0u) << verified.text;
  ASSERT_TRUE(verified.max_path_deviation_m);
  EXPECT_GT(*verified.max_path_deviation_m, 1e-3);  // the optimum leaves the line
  EXPECT_LT(*verified.max_path_deviation_m, 0.2);

  // The same, as if the refined optimum broke its jerk limit on the dense output.
  engine::VerifyResult& v = *study.refined->verification;
  engine::Violation jerk;
  jerk.kind = engine::ViolationKind::kJerk;
  jerk.joint = 1;
  jerk.side = engine::ViolationSide::kUpper;
  jerk.time_s = 0.5;
  jerk.value = 42.0;
  jerk.limit = 100.0;
  v.status = engine::VerifyStatus::kNotVerified;
  v.failures = {jerk};
  study.refined->reached_tolerance = false;
  EXPECT_STREQ(engine::RefinedStatus(*study.refined), "tolerance_not_reached");
  const engine::StudySummary unverified = engine::Summarize(job.model, given, &study);
  EXPECT_EQ(unverified.headline_kind, engine::HeadlineKind::kGivenPath);
  EXPECT_DOUBLE_EQ(unverified.headline_kg, given.dlcc_kg);
  EXPECT_EQ(unverified.refined_verified, false);
  ASSERT_TRUE(unverified.optimum_failure);
  EXPECT_EQ(unverified.optimum_failure->kind, engine::ViolationKind::kJerk);
  EXPECT_NE(unverified.text.find("NOT verified: jerk upper joint2 at t = 0.5 s exceeds its limit by 42"), std::string::npos)
      << unverified.text;
  EXPECT_NE(unverified.text.find("The headline is therefore given path"), std::string::npos) << unverified.text;
  // An ILP that did not converge keeps its own status.
  study.refined->result.status = engine::IlpStatus::kIterationLimit;
  EXPECT_STREQ(engine::RefinedStatus(*study.refined), "iteration_limit");
}

// A corpus case where the four default starts agree on a local optimum (4.0738 kg) and Ipopt
// cold finds a better one (4.2023 kg): biped10's line at 20 set points without ZMP rows or jerk
// limit, in 0.75 of its duration, on GLPK.
jobs::Job BipedLineWhereTheStartsMissTheBestOptimum() {
  jobs::Job job = Load("biped10-line.json");
  job.optimal.intervals = 20;
  job.constraints.zmp = false;
  job.constraints.jerk_max_rad_s3.reset();
  job.task.duration_s *= 0.75;
  job.optimal.ilp.lp = engine::LpBackend::kGlpk;
  return job;
}

// A cross-check that beats every start is not agreement. biped10's line at m = 20 without ZMP
// rows, in 0.75 of the example's duration (a case of the robustness corpus): the four starts
// converge and agree on 4.0738 kg, and Ipopt cold, from the given path, reaches 4.2023 kg on the
// same grid (measured 2026-12-20). The summary must say the starts found a local optimum; on
// arm2's line, where Ipopt agrees, it must not.
TEST(StudySummary, AnIpoptOptimumAboveTheStartsIsReportedAsABetterOptimum) {
  jobs::Job job = BipedLineWhereTheStartsMissTheBestOptimum();
  job.optimal.verify = job.optimal.refine = false;
  job.optimal.ipopt_seeded_start = false;  // what the default starts alone find (the seeded start: below)
  const engine::GivenPathResult given = engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
  const engine::OptimalStudyResult study = engine::RunOptimalStudy(job.model, job.task, job.constraints, job.optimal,
                                                                   given.dlcc_kg, engine::ThreadExecutor(2));
  ASSERT_GE(study.best, 0) << study.agreement.verdict;
  ASSERT_TRUE(study.ipopt);
  const double starts = study.starts[study.best].result.trajectory.m_l;
  const engine::StudySummary s = engine::Summarize(job.model, given, &study);
  std::printf("starts %.9f kg, Ipopt cold %s %.9f kg, warm %s %.9f kg\n", starts, engine::ToString(study.ipopt->cold.status),
              study.ipopt->cold.dlcc_kg, engine::ToString(study.ipopt->warm.status), study.ipopt->warm.dlcc_kg);
  ASSERT_TRUE(s.better_optimum_kg) << s.text;
  EXPECT_GT(*s.better_optimum_kg, starts * (1.0 + engine::kBetterOptimumRelative));
  EXPECT_NE(s.text.find("the starts found a local optimum, not the best one"), std::string::npos) << s.text;

  const jobs::Job arm2 = Load("arm2-line.json");
  engine::OptimalStudyOptions options = arm2.optimal;
  options.verify = options.refine = false;
  const engine::GivenPathResult arm2_given = engine::SolveGivenPath(arm2.model, arm2.task, arm2.constraints, arm2.given_path);
  const engine::OptimalStudyResult agreed = engine::RunOptimalStudy(arm2.model, arm2.task, arm2.constraints, options,
                                                                    arm2_given.dlcc_kg, engine::ThreadExecutor(2));
  const engine::StudySummary none = engine::Summarize(arm2.model, arm2_given, &agreed);
  ASSERT_TRUE(agreed.ipopt && agreed.ipopt->cold.converged());
  EXPECT_FALSE(none.better_optimum_kg) << none.text;
  EXPECT_EQ(none.text.find("local optimum"), std::string::npos) << none.text;
}

// The same task with the default ipopt_seeded_start: the cold cross-check's better optimum
// (4.2023 kg against the default starts' 4.0738, measured 2026-12-24) seeds a fifth start, which
// the ILP takes to the same payload with a first-order certificate; it becomes the best, the
// verification, the refinement and the warm cross-check run again from it, the verdict says so,
// and the summary no longer reports a better optimum than the ILP's.
TEST(StudySummary, ACrossCheckThatBeatsTheStartsSeedsOneMoreStart) {
  jobs::Job job = BipedLineWhereTheStartsMissTheBestOptimum();
  ASSERT_TRUE(job.optimal.ipopt_seeded_start);
  const engine::GivenPathResult given = engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
  const engine::OptimalStudyResult study = engine::RunOptimalStudy(job.model, job.task, job.constraints, job.optimal,
                                                                   given.dlcc_kg, engine::ThreadExecutor(2));
  ASSERT_EQ(study.starts.size(), job.optimal.starts.size() + 1) << study.agreement.verdict;
  const engine::StartOutcome& seeded = study.starts.back();
  EXPECT_EQ(seeded.spec.kind, engine::StartKind::kIpoptCold);
  EXPECT_EQ(seeded.spec.label, "seeded from ipopt_cold");
  ASSERT_EQ(seeded.result.status, engine::IlpStatus::kConverged) << seeded.result.message;
  EXPECT_LE(seeded.result.kkt_residual, job.optimal.ilp.kkt_tolerance);
  ASSERT_TRUE(study.ipopt && study.ipopt->cold.converged());
  EXPECT_NEAR(seeded.result.trajectory.m_l, study.ipopt->cold.dlcc_kg, 1e-6 * study.ipopt->cold.dlcc_kg);
  EXPECT_EQ(study.best, static_cast<int>(study.starts.size()) - 1);
  for (size_t k = 0; k + 1 < study.starts.size(); ++k) {
    const engine::IlpResult& r = study.starts[k].result;
    if (r.status == engine::IlpStatus::kConverged) EXPECT_LT(r.trajectory.m_l, seeded.result.trajectory.m_l * (1 - 1e-3));
  }
  EXPECT_NE(study.agreement.verdict.find("so a start was seeded from it: it converged to"), std::string::npos)
      << study.agreement.verdict;
  // The later stages ran on the seeded optimum.
  ASSERT_TRUE(study.verification && study.refined);
  EXPECT_EQ(study.verification->final_state_error,
            engine::VerifyTrajectory(job.model, job.constraints, seeded.result.trajectory,
                                     [&] {
                                       engine::VerifyOptions v = job.optimal.verify_options;
                                       v.tolerance = job.optimal.refine_tolerance;
                                       return v;
                                     }())
                .final_state_error);
  EXPECT_LT(study.ipopt->warm_relative_difference, 1e-6);
  const engine::StudySummary s = engine::Summarize(job.model, given, &study);
  EXPECT_FALSE(s.better_optimum_kg) << s.text;
}

TEST(MeshStudy, ConvergesWithTheMeshAndReproducesTheStudy) {
  const jobs::Job job = Load("arm2-line.json");
  engine::OptimalStudyOptions options = job.optimal;
  options.ipopt_crosscheck = false;
  options.mesh_study = {20, 40, 80, 160};
  ASSERT_EQ(options.intervals, 40);
  const engine::GivenPathResult given =
      engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
  const engine::OptimalStudyResult study = engine::RunOptimalStudy(
      job.model, job.task, job.constraints, options, given.dlcc_kg, engine::ThreadExecutor(2));
  ASSERT_TRUE(study.refined);
  ASSERT_EQ(study.mesh_study.size(), 4u);
  double last_gap = 1e9, last_change = 1e9, last_refined = 0.0;
  for (const engine::MeshPoint& p : study.mesh_study) {
    ASSERT_EQ(p.euler_status, engine::IlpStatus::kConverged) << p.intervals;
    ASSERT_TRUE(p.refined_kg && p.refined_final_state_error) << p.intervals;
    EXPECT_TRUE(p.reached_tolerance) << p.intervals;
    EXPECT_LT(*p.refined_final_state_error, 1e-6) << p.intervals;  // refine.tolerance, the guarantee
    EXPECT_GT(*p.euler_final_state_error, 1e-2) << "the Euler optimum should miss in continuous time";
    const double gap = std::abs(p.euler_kg - *p.refined_kg);
    EXPECT_LT(gap, last_gap) << "the Euler error should shrink with the mesh, m = " << p.intervals;
    if (last_refined > 0.0) {
      const double change = std::abs(*p.refined_kg - last_refined);
      EXPECT_LT(change, last_change) << "the refined DLCC should converge, m = " << p.intervals;
      last_change = change;
    }
    last_gap = gap;
    last_refined = *p.refined_kg;
    std::printf("mesh m=%4d  Euler %.9f kg (continuous miss %.3g)  refined %.9f kg (miss %.3g)\n",
                p.intervals, p.euler_kg, *p.euler_final_state_error, *p.refined_kg,
                *p.refined_final_state_error);
  }
  // The mesh of the study's own size (40) is the study, number for number.
  EXPECT_EQ(study.mesh_study[1].euler_kg, study.starts[study.best].result.trajectory.m_l);
  EXPECT_EQ(*study.mesh_study[1].refined_kg, study.refined->result.trajectory.m_l);
}

// The refinement's LP carries the torque-speed, joint-limit and ZMP rows at interior check points
// too, its jerk rows are the change of q'' from node to node that the verification measures, and
// a round whose verification finds a violation between the check points is repeated with a check
// point added there. So its optimum keeps every constraint on the integrator's dense output, not
// only at the set points (without the interior rows, arm2's line task broke the lower
// torque-speed line of joint 2 by 1.44 N m just before a node; with the Euler jerk rows it broke
// the jerk limit by 7.9 rad/s^3, and biped10's line task the ZMP's heel bound by 5.5 mm at a
// node). Checked independently of the refinement's own verification: every shipped optimal task,
// re-integrated with the other CVODES method, tighter, at 4x the check points.
TEST(Refinement, KeepsEveryConstraintOnTheDenseOutput) {
  for (const char* name : {"arm2-line.json", "arm2-circle.json", "biped10-line.json", "biped10-circle.json"}) {
    const jobs::Job job = Load(name);
    engine::OptimalStudyOptions options = job.optimal;
    options.ipopt_crosscheck = false;
    ASSERT_EQ(options.refine_ilp.interior_checks, 3);
    const engine::GivenPathResult given =
        engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
    const engine::OptimalStudyResult study = engine::RunOptimalStudy(
        job.model, job.task, job.constraints, options, given.dlcc_kg, engine::ThreadExecutor(2));
    ASSERT_TRUE(study.refined && study.refined->verification) << name;
    EXPECT_TRUE(study.refined->reached_tolerance) << name << ": " << study.refined->verification->message;
    engine::VerifyOptions dense;
    dense.method = engine::IntegratorMethod::kAdams;
    dense.rtol = 1e-13;
    dense.atol = 1e-15;
    dense.checks_per_interval = 4 * options.verify_options.checks_per_interval;
    const engine::VerifyResult again =
        engine::VerifyTrajectory(job.model, job.constraints, study.refined->result.trajectory, dense);
    ASSERT_TRUE(again.integrated()) << name << ": " << again.message;
    // The jerk series a result reports (engine::IntervalJerks) is the quantity the verification
    // holds against the limit: their worst values agree (the verification's q'' at the nodes
    // comes from the integrated state, within 1e-8 of the nodes).
    if (job.constraints.jerk_max_rad_s3) {
      const Eigen::VectorXd& limit = *job.constraints.jerk_max_rad_s3;
      const std::vector<Eigen::VectorXd> jerks = engine::IntervalJerks(job.model, study.refined->result.trajectory);
      ASSERT_EQ(static_cast<int>(jerks.size()), options.intervals);
      double worst = -1e300;
      for (const Eigen::VectorXd& jerk : jerks) worst = std::max(worst, (jerk.cwiseAbs() - limit).maxCoeff());
      const engine::Violation* verified = nullptr;
      for (const engine::Violation& v : study.refined->verification->worst) {
        if (v.kind == engine::ViolationKind::kJerk) verified = &v;
      }
      ASSERT_NE(verified, nullptr) << name;
      EXPECT_NEAR(worst, verified->value, 1e-6 * limit.maxCoeff()) << name;
    }
    const size_t kinds = 2 + (job.constraints.zmp ? 1 : 0) + (job.constraints.jerk_max_rad_s3 ? 1 : 0);
    EXPECT_EQ(again.worst.size(), kinds) << name;
    for (const engine::Violation& v : again.worst) {
      // Each kind over its natural size, as the refinement's tolerance (1e-6) is meant; it holds on
      // the refinement's own check points, and between them a residual of second order in the
      // spacing remains (6.4e-6 of biped10's foot, 0.8 um of ZMP, seen at 4x the points).
      double size = 1.0;
      if (v.kind == engine::ViolationKind::kTorqueSpeed) size = job.model.motors[v.joint].stall_torque_Nm;
      if (v.kind == engine::ViolationKind::kZmp) size = job.model.support->toe_m + job.model.support->heel_m;
      if (v.kind == engine::ViolationKind::kJerk) size = (*job.constraints.jerk_max_rad_s3)[v.joint];
      EXPECT_LE(v.value / size, 1e-5) << name << ": " << engine::ToString(v.kind) << " " << engine::ToString(v.side) << " "
                                      << v.joint << " at t = " << v.time_s << " (" << v.value << ")";
    }
    EXPECT_LE(again.max_scaled_violation, 1e-5) << name;
    // And the LP with the interior rows is still the same LP at the set points: the refined
    // optimum cannot carry more than the one with node rows only.
    options.refine_ilp.interior_checks = 0;
    options.refine_add_checks = false;
    const engine::OptimalStudyResult nodes_only = engine::RunOptimalStudy(
        job.model, job.task, job.constraints, options, given.dlcc_kg, engine::ThreadExecutor(2));
    ASSERT_TRUE(nodes_only.refined) << name;
    EXPECT_LE(study.refined->result.trajectory.m_l, nodes_only.refined->result.trajectory.m_l * (1 + 1e-9));
    std::printf("%s: refined %.6f kg (%d rounds, %d added check points, %.2f s), %.6f kg with the "
                "node rows only; worst scaled violation on 4x the check points %.2g\n",
                name, study.refined->result.trajectory.m_l, study.refined->rounds,
                study.refined->added_checks, study.refined->time_s,
                nodes_only.refined->result.trajectory.m_l, again.max_scaled_violation);
  }
}

// refine.hold = "linear": the refinement's continuous model ramps each interval's torque to the
// next one's. Decoded from the job, refined to the tolerance under that hold, and checked by an
// independent re-integration (Adams, tighter, 4x the check points) under the same hold; under
// the zero-order hold the same torques miss the target, so the hold is really in the model.
TEST(Refinement, LinearHoldRefinesToTheToleranceUnderItsOwnHold) {
  const std::string text = R"({"schema": "dlcc.job/1", "name": "arm2 line, linear hold",
    "robot": {"preset": "arm2"},
    "task": {"path": {"type": "linear", "start_m": [0.069, 0.1035], "end_m": [0.3, 0.3]},
             "time_law": "cubic", "duration_s": 1.0, "ik_seed_rad": [-0.33, 2.63]},
    "constraints": {"torque_speed": true, "joint_limits": true, "jerk_max_rad_s3": 100},
    "solver": {"starts": [{"type": "given_path"}]},
    "refine": {"hold": "linear"}})";
  jobs::DecodeResult decoded = jobs::DecodeJobText(text);
  ASSERT_TRUE(decoded.job) << decoded.problems.size();
  const jobs::Job& job = *decoded.job;
  ASSERT_TRUE(job.optimal.refine_ilp.transition.linear());
  const engine::OptimalStudyOptions options = WithoutIpopt(job);
  const engine::OptimalStudyResult study = StudyOf(job, options);
  ASSERT_TRUE(study.refined && study.refined->verification);
  EXPECT_EQ(study.refined->result.status, engine::IlpStatus::kConverged) << study.refined->result.message;
  EXPECT_TRUE(study.refined->reached_tolerance) << study.refined->verification->message;
  engine::VerifyOptions dense;
  dense.hold = engine::TorqueHold::kLinear;
  dense.method = engine::IntegratorMethod::kAdams;
  dense.rtol = 1e-13;
  dense.atol = 1e-15;
  dense.checks_per_interval = 40;
  const engine::DiscreteTrajectory& refined = study.refined->result.trajectory;
  const engine::VerifyResult again = engine::VerifyTrajectory(job.model, job.constraints, refined, dense);
  ASSERT_TRUE(again.integrated()) << again.message;
  EXPECT_LT(again.final_state_error, 1e-6) << again.message;
  // Under this hold q''' is a function inside the intervals and its rows sit at the check points;
  // between them a second-order residual remains (6.6e-5 of the jerk limit seen at 4x the points).
  EXPECT_LE(again.max_scaled_violation, 2e-4) << again.message;
  dense.hold = engine::TorqueHold::kZeroOrder;
  const engine::VerifyResult held = engine::VerifyTrajectory(job.model, job.constraints, refined, dense);
  ASSERT_TRUE(held.integrated()) << held.message;
  EXPECT_GT(held.final_state_error, 1e-4) << "the linear-hold optimum should miss under the held torque";
  std::printf("linear hold: refined %.6f kg (Euler %.6f kg), %d rounds, %.2f s; final-state error "
              "%.2g under its hold, %.2g under the zero-order hold\n",
              refined.m_l, study.starts[study.best].result.trajectory.m_l, study.refined->rounds,
              study.refined->time_s, again.final_state_error, held.final_state_error);
}

// A refinement round after the first starts its first LP from the last round's last basis
// (IlpResult::warm_start), mapped over the check points the round added: the same optimum, in far
// fewer pivots than the same LP cold (on the UR5 a cold one took 17,252 pivots and 3.2 s). Its
// intervals' transitions integrate on IlpOptions::transition_threads threads, to the same bits.
TEST(Refinement, ALaterRoundStartsFromTheLastRoundsBasisOnAnyNumberOfThreads) {
  const jobs::Job job = Load("biped10-line.json");
  const engine::OptimalStudyOptions options = WithoutIpopt(job);
  const engine::OptimalStudyResult study = StudyOf(job, options);
  ASSERT_TRUE(study.refined);
  const engine::IlpResult& last = study.refined->result;
  ASSERT_EQ(last.status, engine::IlpStatus::kConverged) << last.message;
  ASSERT_TRUE(last.warm_start);
  // One more round as the study would run it, with a check point added in the middle of interval
  // 7: cold, and from the last round's basis.
  engine::IlpOptions round = options.refine_ilp;
  round.static_bound_kg = study.static_bound_kg;
  round.extra_checks.assign(options.intervals, {});
  round.extra_checks[7] = {0.5};
  round.initial_trust_radius = 1e-3;
  const engine::IlpResult cold = engine::SolveIlp(job.model, job.constraints, round, last.trajectory);
  const engine::IlpResult warm =
      engine::SolveIlp(job.model, job.constraints, round, last.trajectory, {}, {}, last.warm_start.get());
  ASSERT_EQ(cold.status, engine::IlpStatus::kConverged) << cold.message;
  ASSERT_EQ(warm.status, engine::IlpStatus::kConverged) << warm.message;
  ASSERT_FALSE(cold.history.empty());
  ASSERT_FALSE(warm.history.empty());
  EXPECT_NEAR(warm.trajectory.m_l, cold.trajectory.m_l, 1e-9 * cold.trajectory.m_l);
  std::printf("first LP: %d pivots cold, %d from the last round's basis\n", cold.history.front().lp_pivots,
              warm.history.front().lp_pivots);
  EXPECT_LT(5 * warm.history.front().lp_pivots, cold.history.front().lp_pivots);
  // The intervals integrated on 3 threads instead of 1: the same round, bit for bit.
  engine::IlpOptions threaded = round;
  threaded.transition_threads = 3;
  const engine::IlpResult parallel =
      engine::SolveIlp(job.model, job.constraints, threaded, last.trajectory, {}, {}, last.warm_start.get());
  ASSERT_EQ(parallel.iterations, warm.iterations);
  EXPECT_EQ(parallel.trajectory.m_l, warm.trajectory.m_l);
  for (size_t j = 0; j < warm.trajectory.tau.size(); ++j) {
    EXPECT_EQ(parallel.trajectory.tau[j], warm.trajectory.tau[j]) << j;
    EXPECT_EQ(parallel.trajectory.q[j + 1], warm.trajectory.q[j + 1]) << j;
  }
}

// The Panda with all 7 joints between the shipped example's end poses in its 1 s: every start and
// Ipopt agree at the static bound, but its open-loop end state moves 4e8 times as much as a torque
// change over its stall torque, so a node defect of 3e-9 ends 5e-3 off the target. The shooting
// (integrate/shooting.h) meets the end state (3e-9, 9e-7 in the independent integration); what is
// left is a torque-speed violation between the check points of 0.02 N m, and the second round,
// with check points added there, ends "infeasible" at a scaled defect of 3e-8: a numerical floor,
// not a problem without a trajectory. The first round's optimum stays the refined result,
// unverified and saying so, with what the failed round said.
TEST(Refinement, ARoundThatFailsLeavesTheLastRoundsOptimumStanding) {
  const jobs::Job job = Load("panda-redundant-turn.json");
  const engine::OptimalStudyResult study = StudyOf(job, WithoutIpopt(job));
  ASSERT_GE(study.best, 0) << study.agreement.verdict;
  EXPECT_EQ(study.agreement.agreeing, 4) << study.agreement.verdict;
  ASSERT_TRUE(study.refined && study.refined->verification);
  const engine::RefinedResult& refined = *study.refined;
  std::printf("Panda refinement: %s after %d rounds, end state off by %.3g: %s\n", engine::RefinedStatus(refined),
              refined.rounds, refined.verification->final_state_error, refined.result.message.c_str());
  // Whatever the later rounds did, the result is a converged ILP optimum with its own verification.
  EXPECT_EQ(refined.result.status, engine::IlpStatus::kConverged) << refined.result.message;
  if (refined.reached_tolerance) return;  // a better engine may verify it one day
  EXPECT_STREQ(engine::RefinedStatus(refined), "tolerance_not_reached");
  EXPECT_FALSE(refined.verification->verified());
  if (refined.rounds > 1 && refined.result.message.find("stands.") == std::string::npos) {
    ADD_FAILURE() << "a later round neither converged nor said it failed: " << refined.result.message;
  }
}

// The same Panda task in 0.8 s (the shipped panda-turn-optimal.json): the end state's sensitivity
// is 8e6 (it grows about like e^(20 T)), the shooting meets the end state in each round, the second round's added check points clear the
// violations between them, and the refined optimum is verified; the four starts and Ipopt cold and
// warm agree. Issue 19's acceptance for a 7-joint arm.
TEST(Refinement, ThePandaWithSevenJointsIsVerifiedWhenShootingMeetsItsEndState) {
  const jobs::Job job = Load("panda-turn-optimal.json");
  const engine::OptimalStudyResult study = StudyOf(job, job.optimal);
  ASSERT_GE(study.best, 0) << study.agreement.verdict;
  EXPECT_EQ(study.agreement.agreeing, 4) << study.agreement.verdict;
  ASSERT_TRUE(study.ipopt);
  EXPECT_TRUE(study.ipopt->cold.converged()) << study.ipopt->cold.message;
  EXPECT_TRUE(study.ipopt->warm.converged()) << study.ipopt->warm.message;
  EXPECT_LE(std::abs(study.ipopt->cold_relative_difference), 1e-6);
  EXPECT_LE(std::abs(study.ipopt->warm_relative_difference), 1e-6);
  ASSERT_TRUE(study.refined && study.refined->verification && study.refined->shooting);
  const engine::RefinedResult& refined = *study.refined;
  std::printf("Panda in 0.8 s: %s after %d rounds, %.9f kg, end state off by %.3g; shooting: %s\n",
              engine::RefinedStatus(refined), refined.rounds, refined.result.trajectory.m_l,
              refined.verification->final_state_error, refined.shooting->message.c_str());
  EXPECT_TRUE(refined.reached_tolerance) << refined.verification->message;
  EXPECT_TRUE(refined.verification->verified()) << refined.verification->message;
  EXPECT_LE(refined.verification->final_state_error, 1e-6);
  EXPECT_TRUE(refined.shooting->reached()) << refined.shooting->message;
  EXPECT_LE(refined.shooting->independent_error, 1e-6);
  if (refined.shooting->iterations > 0) {
    EXPECT_GT(refined.shooting->sensitivity, 1e5);  // the reason it is needed here
  }
  // The refined payload is the starts' (the static bound), to the ILP's tolerance.
  EXPECT_NEAR(refined.result.trajectory.m_l, study.agreement.best_kg, 1e-6 * study.agreement.best_kg);
}

// arm2's line in 0.75 s under its jerk limit: no start finds a feasible trajectory. Each ends
// infeasible, none at the iteration limit (on CLP they crept at a defect of 0.014 to 50 LPs before
// the stall test), and Ipopt, run cold from the first start although no start converged, ends
// infeasible too: the verdict says both.
TEST(OptimalStudyInfeasible, StartsStuckAwayFromFeasibilityStopAndIpoptGivesASecondOpinion) {
  jobs::Job job = Load("arm2-line.json");
  job.task.duration_s = 0.75;
  const engine::OptimalStudyResult study = StudyOf(job, job.optimal);
  EXPECT_LT(study.best, 0) << study.agreement.verdict;
  for (const auto& s : study.starts) {
    EXPECT_EQ(s.result.status, engine::IlpStatus::kInfeasible) << s.spec.label << ": " << s.result.message;
    EXPECT_LE(s.result.iterations, 40) << s.spec.label;
    if (s.result.stopped_by == "defect_stalled") {
      EXPECT_NE(s.result.message.find("No feasible trajectory found from this start"), std::string::npos)
          << s.result.message;
    }
  }
  EXPECT_NE(study.agreement.verdict.find("Ipopt, started cold from the first start, ended infeasible too"),
            std::string::npos)
      << study.agreement.verdict;
  EXPECT_FALSE(study.ipopt);  // no optimum to warm-start from: no cross-check in the result
}

class OptimalStudy : public testing::TestWithParam<std::string> {};

TEST_P(OptimalStudy, StartsConvergeAgreeAndBeatTheGivenPath) {
  const jobs::Job job = Load(GetParam());
  const Solved run = Solve(job, engine::LpBackend::kClp);
  ASSERT_GE(run.study.best, 0) << run.study.agreement.verdict;
  for (const auto& s : run.study.starts) {
    ASSERT_FALSE(s.error) << *s.error;
    EXPECT_EQ(s.result.status, engine::IlpStatus::kConverged) << s.spec.label << ": " << s.result.message;
    EXPECT_LE(s.result.iterations, 30) << s.spec.label;
    // The rows hold to the ILP's scaled tolerance 1e-8 of their natural sizes (stall torque 17 N m,
    // jerk limit 100 rad/s^3): 1e-6 absolute.
    EXPECT_LE(s.result.max_violation, 1e-6) << s.spec.label << " " << s.result.worst_constraint;
    std::printf("%s %-32s %.9f kg, %d LPs, %s, %.3f s\n", GetParam().c_str(), s.spec.label.c_str(),
                s.result.trajectory.m_l, s.result.iterations, s.result.stopped_by.c_str(), s.result.time_s);
  }
  EXPECT_EQ(run.study.agreement.agreeing, run.study.agreement.total) << run.study.agreement.verdict;
  const double best = run.study.agreement.best_kg;
  EXPECT_GE(best, run.given.dlcc_kg * (1.0 - 1e-6));  // DLCC II >= DLCC I, to the given path's 1e-6
  std::printf("%s: DLCC I %.6f, DLCC II %.6f, %s\n", GetParam().c_str(), run.given.dlcc_kg, best,
              run.study.agreement.verdict.c_str());
  // Ipopt on the same discrete problem, warm from the ILP optimum and cold from the first start,
  // agrees. Converged to Ipopt's own tolerance (not its looser "acceptable"), and within 5e-9 of
  // the ILP: the ILP stops at a scaled defect of 1e-8, Ipopt at tol 1e-9; docs/PAPER.md shows
  // 1.96e-9 and 1.44e-9 on biped10's tasks, warm and cold (ipopt_crosscheck_test.cc, kAgreement).
  ASSERT_TRUE(run.study.ipopt);
  EXPECT_EQ(run.study.ipopt->warm.status, engine::IpoptStatus::kConverged) << run.study.ipopt->warm.message;
  EXPECT_LE(run.study.ipopt->warm_relative_difference, 5e-9);
  EXPECT_EQ(run.study.ipopt->cold.status, engine::IpoptStatus::kConverged) << run.study.ipopt->cold.message;
  EXPECT_LE(run.study.ipopt->cold_relative_difference, 5e-9);
  std::printf("%s: Ipopt warm %.9f (%.1e), cold %.9f (%s, %.1e)\n", GetParam().c_str(),
              run.study.ipopt->warm.dlcc_kg, run.study.ipopt->warm_relative_difference,
              run.study.ipopt->cold.dlcc_kg, engine::ToString(run.study.ipopt->cold.status),
              run.study.ipopt->cold_relative_difference);
  // METHOD section 7: the Euler optimum misses its target on the continuous robot; the refined
  // one (the same ILP on CVODES transitions) does not.
  ASSERT_TRUE(run.study.verification);
  // The README: "1.5 to 8.8 rad and rad/s on the shipped examples" (measured 4.31, 1.50, 3.49,
  // 4.01, walking 8.42, 8.76): the discretisation error the refinement exists for, not a rounding
  // residue.
  EXPECT_GT(run.study.verification->final_state_error, 1.0);
  ASSERT_TRUE(run.study.refined);
  EXPECT_EQ(run.study.refined->result.status, engine::IlpStatus::kConverged)
      << run.study.refined->result.message;
  ASSERT_TRUE(run.study.refined->verification);
  // The README: at most refine.tolerance (1e-6) in general, "9e-10 to 2e-8 on the shipped
  // examples" (measured 1.9e-8, 1.5e-8, 2.5e-9, 8.8e-10, walking 4.5e-9, 8.2e-9): 1e-7 on these.
  EXPECT_LT(run.study.refined->verification->final_state_error, 1e-7);
  // An independent re-integration of the refined profile, tighter and with the other method.
  engine::VerifyOptions adams;
  adams.method = engine::IntegratorMethod::kAdams;
  adams.rtol = 1e-13;
  adams.atol = 1e-15;
  const engine::VerifyResult again = engine::VerifyTrajectory(
      job.model, job.constraints, run.study.refined->result.trajectory, adams);
  ASSERT_TRUE(again.integrated()) << again.message;
  EXPECT_LT(again.final_state_error, 1e-7) << again.message;
  std::printf("%s: Euler final-state error %.3g, refined %.3g kg with final-state error %.3g\n",
              GetParam().c_str(), run.study.verification->final_state_error,
              run.study.refined->result.trajectory.m_l,
              run.study.refined->verification->final_state_error);
  // The other LP backend reaches the same optimum.
  const Solved glpk = Solve(job, engine::LpBackend::kGlpk);
  ASSERT_GE(glpk.study.best, 0);
  // Another LP backend or assembly, the same optimum to the ILP's tolerance (solver.tolerance 1e-8;
  // docs/PERFORMANCE.md reports it so).
  EXPECT_NEAR(glpk.study.agreement.best_kg, best, 1e-8 * best);
  // The paper's condensed assembly of the same LP reaches the same optimum.
  const Solved condensed = Solve(job, engine::LpBackend::kClp, engine::Assembly::kCondensed);
  ASSERT_GE(condensed.study.best, 0);
  EXPECT_NEAR(condensed.study.agreement.best_kg, best, 1e-8 * best);
  EXPECT_EQ(condensed.study.agreement.agreeing, condensed.study.agreement.total);
}

INSTANTIATE_TEST_SUITE_P(Examples, OptimalStudy,
                         testing::Values("arm2-line.json", "arm2-circle.json", "biped10-line.json",
                                         "biped10-circle.json", "biped10-line-walking.json",
                                         "biped10-circle-walking.json"),
                         [](const auto& info) {
                           std::string name = info.param.substr(0, info.param.size() - 5);
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

}  // namespace
}  // namespace dlcc
