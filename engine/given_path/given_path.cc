#include "engine/given_path/given_path.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include <Eigen/Geometry>

#include "engine/problem/rows.h"
#include "engine/util/demand.h"
#include "engine/util/option_checks.h"

namespace dlcc::engine {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A row counts as violated without payload when a - c exceeds this, relative to the row's size.
constexpr double kViolationTolerance = 1e-9;
// Sampled local minima within this fraction of the best of their constraint are refined.
constexpr double kCandidateBand = 0.05;

double Ratio(const ConstraintRow& row) { return row.b > 0.0 ? (row.c - row.a) / row.b : kInf; }

double RowExcess(const ConstraintRow& row) {
  const double scale = std::max({1.0, std::abs(row.a), std::abs(row.c)});
  return (row.a - row.c) / scale;
}

bool DependsOnPayload(ConstraintKind kind) {
  return kind == ConstraintKind::kTorqueSpeed || kind == ConstraintKind::kZmp;
}

std::string JointName(const Model& model, int joint) {
  return joint >= 0 ? model.active_joint_names[joint] : std::string();
}

std::string Number(double value) {
  std::ostringstream text;
  text.precision(6);
  text << value;
  return text.str();
}

// With a support schedule, which edge of which feet a ZMP bound is at time t: " (the front toe,
// in double support)"; empty without a schedule.
std::string SupportEdge(const Model& model, Side side, double t_s) {
  if (!model.support || model.support->phases.empty()) return "";
  const SupportPhase& phase = model.support->phases[model.support->PhaseAt(t_s)];
  const bool upper = side == Side::kUpper;
  if (phase.stance == Stance::kDouble) {
    return upper ? " (the front toe, in double support)" : " (the rear heel, in double support)";
  }
  return std::string(" (the ") + (upper ? "toe" : "heel") + " of the " + ToString(phase.stance) +
         " foot, in single support)";
}

std::string Explain(const Model& model, const Certificate& c, bool infeasible) {
  std::ostringstream text;
  const std::string side = c.side == Side::kUpper ? "upper" : "lower";
  const std::string joint = c.joint >= 0 ? " of joint " + JointName(model, c.joint)
                            : c.constraint == ConstraintKind::kZmp ? SupportEdge(model, c.side, c.time_s)
                                                                    : "";
  const std::string at = " at t = " + Number(c.time_s) + " s";
  if (infeasible) {
    text << "The trajectory violates the " << side << " " << ToString(c.constraint) << " bound"
         << joint << at << " even without payload (by " << Number(c.value)
         << " relative); no payload can be carried on it.";
  } else {
    text << "The payload is limited to " << Number(c.value) << " kg by the " << side << " "
         << ToString(c.constraint) << " bound" << joint << at << ".";
  }
  return text.str();
}

// Golden-section search for the minimum of f on [lo, hi].
template <typename F>
std::pair<double, double> GoldenMinimum(F&& f, double lo, double hi, double tolerance) {
  const double ratio = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = hi - ratio * (hi - lo), x2 = lo + ratio * (hi - lo);
  double f1 = f(x1), f2 = f(x2);
  while (hi - lo > tolerance) {
    if (f1 <= f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - ratio * (hi - lo);
      f1 = f(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + ratio * (hi - lo);
      f2 = f(x2);
    }
  }
  const double x = f1 <= f2 ? x1 : x2;
  return {x, std::min(f1, f2)};
}

}  // namespace

void EvaluateRows(const Model& model, DynamicsData& data, const ConstraintSet& constraints,
                  const JointState& state, std::vector<ConstraintRow>* rows) {
  const int n = model.dof();
  rows->clear();
  data.SetTime(model, state.t_s);
  if (constraints.torque_speed) {
    Eigen::VectorXd tau_0(n), tau_p(n);
    InverseDynamicsSplit(model, data, state.q, state.qd, state.qdd, tau_0, tau_p);
    for (int j = 0; j < n; ++j) {
      const auto sides = TorqueSpeedRows::AffineInPayload(model.motors[j], tau_0[j], tau_p[j], state.qd[j]);
      rows->push_back({ConstraintKind::kTorqueSpeed, j, Side::kUpper, sides[0][0], sides[0][1], sides[0][2]});
      rows->push_back({ConstraintKind::kTorqueSpeed, j, Side::kLower, sides[1][0], sides[1][1], sides[1][2]});
    }
  }
  if (constraints.zmp) {
    DLCC_DEMAND(model.support.has_value());
    const ZmpTerms z = ComputeZmp(model, data, state.q, state.qd, state.qdd);
    // N <= x_toe D and x_heel D <= N, multiplied through by the denominator D (rows.h ZmpRows).
    for (int side = 0; side < 2; ++side) {
      const std::array<double, 2> affine = ZmpRows::AffineInPayload(z, side);
      rows->push_back({ConstraintKind::kZmp, -1, side == 0 ? Side::kUpper : Side::kLower, affine[0], affine[1], 0.0});
    }
  }
  if (constraints.joint_limits) {
    for (int j = 0; j < n; ++j) {
      if (std::isfinite(model.q_upper_rad[j])) {
        rows->push_back({ConstraintKind::kJointLimits, j, Side::kUpper, state.q[j], 0.0,
                         model.q_upper_rad[j]});
      }
      if (std::isfinite(model.q_lower_rad[j])) {
        rows->push_back({ConstraintKind::kJointLimits, j, Side::kLower, -state.q[j], 0.0,
                         -model.q_lower_rad[j]});
      }
    }
  }
  if (constraints.jerk_max_rad_s3) {
    for (int j = 0; j < n; ++j) {
      const double limit = (*constraints.jerk_max_rad_s3)[j];
      rows->push_back({ConstraintKind::kJerk, j, Side::kUpper, state.qddd[j], 0.0, limit});
      rows->push_back({ConstraintKind::kJerk, j, Side::kLower, -state.qddd[j], 0.0, limit});
    }
  }
}

double StaticCapacity(const Model& model, DynamicsData& data, const Eigen::VectorXd& q, double t_s) {
  JointState rest;
  rest.t_s = t_s;
  rest.q = q;
  rest.qd = rest.qdd = rest.qddd = Eigen::VectorXd::Zero(model.dof());
  ConstraintSet torque_only;
  torque_only.joint_limits = false;
  std::vector<ConstraintRow> rows;
  EvaluateRows(model, data, torque_only, rest, &rows);
  double capacity = kInf;
  for (const ConstraintRow& row : rows) {
    if (row.a > row.c) return 0.0;
    capacity = std::min(capacity, Ratio(row));
  }
  return capacity;
}

const char* ToString(GivenPathStatus status) {
  switch (status) {
    case GivenPathStatus::kOk:
      return "ok";
    case GivenPathStatus::kInfeasibleWithoutPayload:
      return "infeasible_without_payload";
    case GivenPathStatus::kPathFailed:
      return "path_failed";
  }
  return "?";
}

bool GivenPathOptions::IsValid(std::string* why) const {
  return OptionChecks(why).AtLeast("samples", samples, 11).Positive("refine_tolerance_s", refine_tolerance_s).ok();
}

GivenPathResult SolveGivenPath(const Model& model, const Task& task,
                               const ConstraintSet& constraints, const GivenPathOptions& options) {
  DLCC_DEMAND(options.IsValid(nullptr));
  DLCC_DEMAND(!constraints.zmp || model.support.has_value());
  GivenPathResult result;
  result.samples = options.samples;
  JointTrajectory trajectory(model, task);
  std::vector<JointState> states;
  if (auto failure = trajectory.Sample(options.samples, &states)) {
    result.status = GivenPathResult::Status::kPathFailed;
    result.message = failure->message;
    result.path_failure = failure;
    return result;
  }
  DynamicsData data(model);
  const int n = model.dof();

  // Rows at every sample; the row order is the same at every sample.
  std::vector<std::vector<ConstraintRow>> rows(states.size());
  for (size_t k = 0; k < states.size(); ++k) EvaluateRows(model, data, constraints, states[k], &rows[k]);
  const size_t row_count = rows.front().size();

  // Violations without payload.
  Certificate worst_violation;
  double worst = 0.0;
  for (size_t k = 0; k < states.size(); ++k) {
    for (const ConstraintRow& row : rows[k]) {
      const double v = RowExcess(row);
      if (v > kViolationTolerance && v > worst) {
        worst = v;
        worst_violation = {row.constraint, row.joint, states[k].t_s, row.side, v};
      }
    }
  }

  // Pass/fail margins.
  for (size_t k = 0; k < states.size(); ++k) {
    for (const ConstraintRow& row : rows[k]) {
      const double margin = row.c - row.a;
      if (row.constraint == ConstraintKind::kJointLimits) {
        result.worst_joint_limit_margin_rad =
            std::min(result.worst_joint_limit_margin_rad.value_or(kInf), margin);
      } else if (row.constraint == ConstraintKind::kJerk) {
        result.worst_jerk_margin_rad_s3 =
            std::min(result.worst_jerk_margin_rad_s3.value_or(kInf), margin);
      }
    }
  }
  result.joint_limits_ok = result.worst_joint_limit_margin_rad.value_or(0.0) >= 0.0;
  result.jerk_ok = result.worst_jerk_margin_rad_s3.value_or(0.0) >= 0.0;

  // Per-row sampled minima, then refinement of the promising ones.
  std::map<ConstraintKind, Certificate> best_by_kind;
  std::map<ConstraintKind, double> sampled_best;
  for (size_t r = 0; r < row_count; ++r) {
    for (size_t k = 0; k < states.size(); ++k) {
      const ConstraintRow& row = rows[k][r];
      if (!DependsOnPayload(row.constraint)) continue;
      auto it = sampled_best.find(row.constraint);
      const double value = Ratio(row);
      if (it == sampled_best.end() || value < it->second) sampled_best[row.constraint] = value;
    }
  }
  std::vector<ConstraintRow> scratch;
  JointState probe;
  for (size_t r = 0; r < row_count; ++r) {
    const ConstraintKind kind = rows.front()[r].constraint;
    if (!DependsOnPayload(kind)) continue;
    const double band = sampled_best[kind] * (1.0 + kCandidateBand);
    for (size_t k = 0; k < states.size(); ++k) {
      const double value = Ratio(rows[k][r]);
      if (!std::isfinite(value) || value > band) continue;
      const double left = k > 0 ? Ratio(rows[k - 1][r]) : kInf;
      const double right = k + 1 < states.size() ? Ratio(rows[k + 1][r]) : kInf;
      if (value > left || value > right) continue;  // not a sampled local minimum
      Certificate candidate{kind, rows[k][r].joint, states[k].t_s, rows[k][r].side, value};
      if (options.refine) {
        const double lo = k > 0 ? states[k - 1].t_s : states[k].t_s;
        const double hi = k + 1 < states.size() ? states[k + 1].t_s : states[k].t_s;
        const Eigen::VectorXd seed = states[k].q;
        auto ratio_at = [&](double t) {
          if (trajectory.At(t, seed, &probe, /*with_jerk=*/false)) return kInf;
          EvaluateRows(model, data, constraints, probe, &scratch);
          return Ratio(scratch[r]);
        };
        if (hi > lo) {
          const auto [t_min, v_min] = GoldenMinimum(ratio_at, lo, hi, options.refine_tolerance_s);
          if (v_min < candidate.value) {
            candidate.time_s = t_min;
            candidate.value = v_min;
          }
        }
      }
      auto it = best_by_kind.find(kind);
      if (it == best_by_kind.end() || candidate.value < it->second.value) best_by_kind[kind] = candidate;
    }
  }

  if (best_by_kind.count(ConstraintKind::kTorqueSpeed) != 0) {
    result.torque_speed_dlcc_kg = std::max(0.0, best_by_kind[ConstraintKind::kTorqueSpeed].value);
    result.torque_only_dlcc_kg = result.torque_speed_dlcc_kg;
  }
  if (best_by_kind.count(ConstraintKind::kZmp) != 0) {
    result.zmp_dlcc_kg = std::max(0.0, best_by_kind[ConstraintKind::kZmp].value);
  }
  // Torque-only: infeasible torque rows make it zero too.
  for (size_t k = 0; k < states.size() && constraints.torque_speed; ++k) {
    for (const ConstraintRow& row : rows[k]) {
      if (row.constraint == ConstraintKind::kTorqueSpeed && RowExcess(row) > kViolationTolerance) {
        result.torque_only_dlcc_kg = 0.0;
      }
    }
  }

  if (worst > 0.0) {
    result.status = GivenPathResult::Status::kInfeasibleWithoutPayload;
    result.dlcc_kg = 0.0;
    result.limited_by = worst_violation;
    result.message = Explain(model, worst_violation, true);
  } else {
    result.status = GivenPathResult::Status::kOk;
    result.dlcc_kg = kInf;
    for (const auto& [kind, certificate] : best_by_kind) {
      if (certificate.value < result.dlcc_kg) {
        result.dlcc_kg = certificate.value;
        result.limited_by = certificate;
      }
    }
    result.message = std::isfinite(result.dlcc_kg)
                             ? Explain(model, result.limited_by, false)
                             : "No enabled constraint depends on the payload: it is unbounded.";
  }

  if (constraints.torque_speed) {
    result.static_capacity_start_kg = StaticCapacity(model, data, states.front().q, states.front().t_s);
    result.static_capacity_end_kg = StaticCapacity(model, data, states.back().q, states.back().t_s);
    result.static_capacity_kg =
        std::min(*result.static_capacity_start_kg, *result.static_capacity_end_kg);
  }

  // Series at the DLCC.
  const double m = std::isfinite(result.dlcc_kg) ? result.dlcc_kg : 0.0;
  GivenPathSeries& s = result.series;
  ToolKinematics tool(n);
  DynamicsData task_frame(model);
  Eigen::VectorXd tau_0(n), tau_p(n);
  for (const JointState& state : states) {
    s.t_s.push_back(state.t_s);
    s.q.push_back(state.q);
    s.qd.push_back(state.qd);
    s.qdd.push_back(state.qdd);
    s.qddd.push_back(state.qddd);
    data.SetTime(model, state.t_s);
    InverseDynamicsSplit(model, data, state.q, state.qd, state.qdd, tau_0, tau_p);
    s.tau_Nm.push_back(tau_0 + m * tau_p);
    Eigen::VectorXd lower(n), upper(n);
    for (int j = 0; j < n; ++j) {
      lower[j] = model.motors[j].LowerTorque(state.qd[j]);
      upper[j] = model.motors[j].UpperTorque(state.qd[j]);
    }
    s.tau_lower_Nm.push_back(lower);
    s.tau_upper_Nm.push_back(upper);
    if (model.support) {
      s.zmp_x_m.push_back(ComputeZmp(model, data, state.q, state.qd, state.qdd).X(m));
      s.zmp_lower_m.push_back(model.support->LowerX(state.t_s));
      s.zmp_upper_m.push_back(model.support->UpperX(state.t_s));
    }
    ComputeToolKinematics(model, data, state.q, state.qd, state.qdd, &tool);
    s.ee_m.push_back(tool.position_m);
    if (task.space == Task::Space::kCartesian) {
      // The task's path is fixed to the robot as it stands at t = 0 (driven joints at their
      // angles then, joint_trajectory.h), so the tool is tracked in that frame.
      if (!model.driven.empty()) {
        task_frame.SetTime(model, 0.0);
        ComputeToolKinematics(model, task_frame, state.q, state.qd, state.qdd, &tool);
      }
      const double path_s = EvaluateTimeLaw(task.time_law, state.t_s, task.duration_s).s;
      CurveSample point;
      task.path.Evaluate(path_s, &point);
      const ToolTarget target = task.TargetAt(path_s, point.value);
      if (!result.tracking) result.tracking.emplace();
      PathTracking& tracking = *result.tracking;
      double distance2 = 0.0;
      for (int k = 0; k < 3; ++k) {
        if (task.coordinates.position[k]) distance2 += std::pow(tool.position_m[k] - target.position_m[k], 2);
      }
      if (std::sqrt(distance2) >= tracking.position_error_m) {
        tracking.position_error_m = std::sqrt(distance2);
        tracking.position_at_s = state.t_s;
      }
      std::optional<double> angle;
      if (task.coordinates.orientation == OrientationMode::kFull) {
        angle = Eigen::AngleAxisd(target.rotation.transpose() * tool.rotation).angle();
      } else if (task.coordinates.orientation == OrientationMode::kToolAxis) {
        const Eigen::Vector3d axis = tool.rotation * task.coordinates.tool_axis;
        angle = std::atan2(axis.cross(target.direction).norm(), axis.dot(target.direction));
      }
      if (angle && (!tracking.orientation_error_rad || *angle >= *tracking.orientation_error_rad)) {
        tracking.orientation_error_rad = *angle;
        tracking.orientation_at_s = state.t_s;
      }
    }
  }
  return result;
}

}  // namespace dlcc::engine
