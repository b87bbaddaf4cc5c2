#include "engine/study/study_summary.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "engine/dynamics/dynamics.h"

namespace dlcc::engine {
namespace {

std::string Kg(double value) {
  std::ostringstream text;
  text.precision(4);
  text << std::fixed << value << " kg";
  return text.str();
}

// Distance from p to the segment [a, b].
double SegmentDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double length2 = ab.squaredNorm();
  const double s = length2 > 0.0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
  return (a + s * ab - p).norm();
}

// Largest distance of the tool at the joint vectors `q` from the polyline `curve`.
double MaxDeviation(const Model& model, const std::vector<Eigen::VectorXd>& q,
                    const std::vector<Eigen::Vector3d>& curve) {
  DynamicsData data(model);
  Eigen::Vector3d position;
  Eigen::MatrixXd jacobian(3, model.dof());
  double worst = 0.0;
  for (const Eigen::VectorXd& at : q) {
    ComputeToolJacobian(model, data, at, &position, jacobian);
    double nearest = std::numeric_limits<double>::infinity();
    if (curve.size() == 1) nearest = (curve.front() - position).norm();
    for (size_t k = 0; k + 1 < curve.size(); ++k) {
      nearest = std::min(nearest, SegmentDistance(position, curve[k], curve[k + 1]));
    }
    worst = std::max(worst, nearest);
  }
  return worst;
}

std::string LimitedBy(const Model& model, const GivenPathResult& g) {
  std::ostringstream text;
  text.precision(3);
  text << "limited by " << ToString(g.limited_by.constraint) << " " << ToString(g.limited_by.side);
  if (g.limited_by.joint >= 0 && g.limited_by.joint < model.dof()) {
    text << " " << model.active_joint_names[g.limited_by.joint];
  }
  text << " at t = " << std::fixed << g.limited_by.time_s << " s";
  return text.str();
}

}  // namespace

const char* ToString(HeadlineKind kind) {
  switch (kind) {
    case HeadlineKind::kGivenPath:
      return "given_path";
    case HeadlineKind::kOptimalEuler:
      return "optimal_euler";
    case HeadlineKind::kRefined:
      return "refined";
  }
  return "?";
}

const char* RefinedStatus(const RefinedResult& refined) {
  if (refined.result.status == IlpStatus::kConverged && !refined.reached_tolerance) {
    return "tolerance_not_reached";
  }
  return ToString(refined.result.status);
}

StudySummary Summarize(const Model& model, const GivenPathResult& given_path,
                       const OptimalStudyResult* optimal) {
  StudySummary s;
  s.given_path_kg = given_path.dlcc_kg;
  const bool path_ok = given_path.status != GivenPathResult::Status::kPathFailed;
  std::ostringstream path_text;
  if (given_path.status == GivenPathResult::Status::kOk) {
    path_text << "On your path: " << Kg(given_path.dlcc_kg) << " (" << LimitedBy(model, given_path) << ").";
  } else {
    path_text << "On your path: " << Kg(given_path.dlcc_kg) << ". " << given_path.message;
  }
  s.headline_kind = HeadlineKind::kGivenPath;
  s.headline_kg = given_path.dlcc_kg;
  s.headline = "given path (DLCC I on your own path)";
  if (optimal == nullptr || optimal->best < 0) {
    s.text = path_text.str();
    if (optimal != nullptr) s.text += " No start of the optimal trajectory converged: " + optimal->agreement.verdict;
    return s;
  }
  const DiscreteTrajectory& euler = optimal->starts[optimal->best].result.trajectory;
  s.optimal_kg = euler.m_l;
  if (optimal->verification) s.optimal_verified = optimal->verification->verified();
  const RefinedResult* refined =
      optimal->refined && optimal->refined->result.status == IlpStatus::kConverged ? &*optimal->refined : nullptr;
  if (refined != nullptr) {
    s.refined_kg = refined->result.trajectory.m_l;
    s.refined_verified = refined->verification && refined->verification->verified();
  }
  // The optimum shown beside the path: the refined one, else the Euler one.
  const DiscreteTrajectory& shown = refined != nullptr ? refined->result.trajectory : euler;
  const std::optional<VerifyResult>& shown_check = refined != nullptr ? refined->verification : optimal->verification;
  const bool shown_verified = refined != nullptr ? *s.refined_verified : s.optimal_verified.value_or(false);
  if (shown_check && !shown_check->verified() && !shown_check->failures.empty()) {
    s.optimum_failure = shown_check->failures.front();
  }
  if (path_ok && given_path.series.ee_m.size() >= 1) {
    // The dense output where it is the planned motion (verified), else the plan's own nodes.
    const std::vector<Eigen::VectorXd>& q =
        shown_verified && shown_check && !shown_check->q.empty() ? shown_check->q : shown.q;
    s.max_path_deviation_m = MaxDeviation(model, q, given_path.series.ee_m);
  }
  // The headline: the largest value the continuous robot bears out.
  auto consider = [&](HeadlineKind kind, double kg, const char* label) {
    if (kg > s.headline_kg || (s.headline_kind == HeadlineKind::kGivenPath && !path_ok)) {
      s.headline_kind = kind;
      s.headline_kg = kg;
      s.headline = label;
    }
  };
  if (s.optimal_verified.value_or(false)) consider(HeadlineKind::kOptimalEuler, euler.m_l, "optimal trajectory (explicit Euler, verified in continuous time)");
  if (s.refined_verified.value_or(false)) consider(HeadlineKind::kRefined, *s.refined_kg, "refined optimal trajectory (verified in continuous time)");

  std::ostringstream text;
  text << path_text.str() << " On the best trajectory between the same end poses: " << Kg(shown.m_l) << " ("
       << (refined != nullptr ? "refined" : "explicit Euler");
  if (shown_verified) {
    text << ", verified in continuous time)";
  } else if (s.optimum_failure) {
    text << ", NOT verified: " << DescribeViolation(model, *s.optimum_failure) << ")";
  } else {
    text << ", not verified in continuous time)";
  }
  if (s.max_path_deviation_m) {
    std::ostringstream cm;
    cm.precision(1);
    cm << std::fixed << 100.0 * *s.max_path_deviation_m;
    text << ", which leaves your path by up to " << cm.str() << " cm";
  }
  text << ".";
  if (!shown_verified) text << " The headline is therefore " << s.headline << ": " << Kg(s.headline_kg) << ".";
  // A cross-check that beats the ILP is not agreement: say that the starts' optimum is a local one.
  if (optimal->ipopt) {
    for (const auto& [run, by] : {std::pair<const IpoptResult*, const char*>{&optimal->ipopt->cold, "cold"},
                                  {&optimal->ipopt->warm, "warm"}}) {
      if (run->converged() && run->dlcc_kg > euler.m_l * (1.0 + kBetterOptimumRelative) &&
          (!s.better_optimum_kg || run->dlcc_kg > *s.better_optimum_kg)) {
        s.better_optimum_kg = run->dlcc_kg;
        s.better_optimum_by = by;
      }
    }
    if (s.better_optimum_kg) {
      std::ostringstream percent;
      percent.precision(2);
      percent << std::fixed << 100.0 * (*s.better_optimum_kg / euler.m_l - 1.0);
      text << " But the Ipopt cross-check (" << s.better_optimum_by << " start) reached " << Kg(*s.better_optimum_kg)
           << " on the same Euler grid, " << percent.str() << "% above the starts' " << Kg(euler.m_l)
           << ": the starts found a local optimum, not the best one.";
    }
  }
  s.text = text.str();
  return s;
}

}  // namespace dlcc::engine
