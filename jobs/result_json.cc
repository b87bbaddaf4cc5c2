#include "jobs/result_json.h"

#include <cmath>
#include <sstream>

#include "engine/dynamics/dynamics.h"
#include "engine/problem/series.h"

namespace dlcc::jobs {
namespace {

using nlohmann::json;

json Number(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }

json Optional(const std::optional<double>& value) {
  return value ? Number(*value) : json(nullptr);
}

json Rows(const std::vector<Eigen::VectorXd>& rows) {
  json out = json::array();
  for (const Eigen::VectorXd& row : rows) out.push_back(std::vector<double>(row.data(), row.data() + row.size()));
  return out;
}

}  // namespace

json GivenPathToJson(const Job& job, const engine::GivenPathResult& r) {
  const engine::Model& model = job.model;
  json out;
  out["status"] = engine::ToString(r.status);
  out["dlcc_kg"] = Number(r.dlcc_kg);
  out["torque_only_dlcc_kg"] = Optional(r.torque_only_dlcc_kg);
  json by_constraint = json::object();
  if (job.constraints.torque_speed) by_constraint["torque_speed"] = Optional(r.torque_speed_dlcc_kg);
  if (job.constraints.zmp) by_constraint["zmp"] = Optional(r.zmp_dlcc_kg);
  out["dlcc_by_constraint_kg"] = by_constraint;
  out["limited_by"] = {
      {"constraint", engine::ToString(r.limited_by.constraint)},
      {"joint", r.limited_by.joint >= 0 ? json(model.active_joint_names[r.limited_by.joint])
                                        : json(nullptr)},
      {"time_s", r.limited_by.time_s},
      {"side", engine::ToString(r.limited_by.side)}};
  out["explanation"] = r.message;
  out["static_capacity_kg"] = Optional(r.static_capacity_kg);
  out["static_capacity"] = {{"start_kg", Optional(r.static_capacity_start_kg)},
                            {"end_kg", Optional(r.static_capacity_end_kg)}};
  out["checks"] = {
      {"joint_limits", {{"ok", r.joint_limits_ok}, {"worst_margin_rad", Optional(r.worst_joint_limit_margin_rad)}}},
      {"jerk", {{"ok", r.jerk_ok}, {"worst_margin_rad_s3", Optional(r.worst_jerk_margin_rad_s3)}}}};
  out["samples"] = r.samples;
  if (!job.redundancy_resolution.empty()) {
    // Which configuration the given path is, among the many that hold the task.
    out["redundancy"] = {{"resolution", job.redundancy_resolution},
                         {"posture_rad", std::vector<double>(job.task.posture_rad.data(),
                                                             job.task.posture_rad.data() + job.task.posture_rad.size())},
                         {"weights", std::vector<double>(job.task.posture_weights.data(),
                                                         job.task.posture_weights.data() + job.task.posture_weights.size())},
                         {"meaning", "each sample is the configuration nearest posture_rad, in the norm "
                                     "weighted by weights, among those that hold the task"}};
  }
  if (r.tracking) {
    out["tracking"] = {{"position_error_m", r.tracking->position_error_m},
                       {"position_at_s", r.tracking->position_at_s},
                       {"orientation_error_rad", Optional(r.tracking->orientation_error_rad)},
                       {"orientation_at_s", Optional(r.tracking->orientation_at_s)}};
  }
  const engine::GivenPathSeries& s = r.series;
  json series;
  series["t_s"] = s.t_s;
  series["q_rad"] = Rows(s.q);
  series["qd_rad_s"] = Rows(s.qd);
  series["qdd_rad_s2"] = Rows(s.qdd);
  series["qddd_rad_s3"] = Rows(s.qddd);
  series["tau_Nm"] = Rows(s.tau_Nm);
  series["tau_lower_Nm"] = Rows(s.tau_lower_Nm);
  series["tau_upper_Nm"] = Rows(s.tau_upper_Nm);
  if (!s.zmp_x_m.empty()) {
    series["zmp_x_m"] = s.zmp_x_m;
    series["zmp_lower_m"] = s.zmp_lower_m;
    series["zmp_upper_m"] = s.zmp_upper_m;
  }
  json ee = json::array();
  for (const Eigen::Vector3d& p : s.ee_m) ee.push_back({p.x(), p.y(), p.z()});
  series["ee_m"] = ee;
  out["series"] = series;
  return out;
}

namespace {

// What m_l is: the paper's point at the tool point, or a rigid body fixed to the tool link.
json PayloadToJson(const engine::Model& model) {
  const engine::PayloadBody& p = model.tool.payload;
  const engine::Body& tool = model.bodies[model.tool.body];
  const Eigen::Matrix3d& J = p.inertia_per_kg_m2;
  return {{"kind", p.IsPointAtTool() ? "point_mass" : "rigid_body"},
          {"tool_link", tool.name},
          {"com_offset_m", {p.com_offset_m.x(), p.com_offset_m.y(), p.com_offset_m.z()}},
          {"inertia_per_kg_m2",
           {{"ixx", J(0, 0)}, {"iyy", J(1, 1)}, {"izz", J(2, 2)},
            {"ixy", J(0, 1)}, {"ixz", J(0, 2)}, {"iyz", J(1, 2)}}}};
}

}  // namespace

json ResultToJson(const Job& job, const engine::GivenPathResult& given_path,
                  const engine::OptimalStudyResult* optimal, const Timings& timings) {
  json out;
  out["schema"] = std::string(kResultSchema);
  if (!job.name.empty()) out["job_name"] = job.name;
  json motors = json::array();
  for (int k = 0; k < job.model.dof(); ++k) {
    const engine::Motor& m = job.model.motors[k];
    motors.push_back({{"joint", job.model.active_joint_names[k]},
                      {"stall_torque_Nm", m.stall_torque_Nm},
                      {"no_load_speed_rad_s", m.no_load_speed_rad_s},
                      {"armature_kgm2", job.model.bodies[job.model.dof_body[k]].armature_kgm2},
                      {"source", k < static_cast<int>(job.motor_sources.size()) ? job.motor_sources[k] : "job"}});
  }
  out["robot"] = {{"name", job.robot_label},
                  {"active_joints", job.model.active_joint_names},
                  {"dof", job.model.dof()},
                  {"motors", motors}};
  if (!job.model.driven.empty()) {
    json driven = json::array();
    for (const engine::DrivenJoint& d : job.model.driven) driven.push_back(d.name);
    out["robot"]["driven_joints"] = driven;
  }
  if (job.model.support && !job.model.support->phases.empty()) {
    json phases = json::array();
    for (const engine::SupportPhase& p : job.model.support->phases) {
      phases.push_back({{"until_s", p.until_s}, {"stance", engine::ToString(p.stance)},
                        {"lower_x_m", p.lower_x_m}, {"upper_x_m", p.upper_x_m}});
    }
    out["robot"]["support_phases"] = phases;
  }
  out["payload"] = PayloadToJson(job.model);
  out["given_path"] = GivenPathToJson(job, given_path);
  // The summary (engine/study/study_summary.h): the user's path first, then the optimum with its
  // continuous-time verdict; the headline is the largest verified value, labelled.
  const engine::StudySummary s = engine::Summarize(job.model, given_path, optimal);
  auto optional_bool = [](const std::optional<bool>& b) { return b ? json(*b) : json(nullptr); };
  json summary = {{"text", s.text},
                  {"dlcc_given_path_kg", Number(s.given_path_kg)},
                  {"given_path_status", engine::ToString(given_path.status)},
                  {"headline_dlcc_kg", Number(s.headline_kg)},
                  {"headline", s.headline},
                  {"headline_kind", engine::ToString(s.headline_kind)}};
  if (optimal != nullptr) {
    out["optimal"] = OptimalToJson(job, *optimal);
    if (optimal->ipopt) out["crosscheck"] = CrosscheckToJson(*optimal);
    if (optimal->refined) out["refined"] = RefinedToJson(job, *optimal->refined, optimal->mesh_study);
    summary["dlcc_optimal_kg"] = Optional(s.optimal_kg);
    summary["optimal_verified"] = optional_bool(s.optimal_verified);
    summary["dlcc_refined_kg"] = Optional(s.refined_kg);
    summary["refined_verified"] = optional_bool(s.refined_verified);
    summary["max_path_deviation_m"] = Optional(s.max_path_deviation_m);
    summary["optimum_failure"] = s.optimum_failure ? ViolationToJson(job, *s.optimum_failure) : json(nullptr);
    if (s.optimal_kg && given_path.dlcc_kg > 0.0) {
      summary["gain_percent"] = 100.0 * (*s.optimal_kg - given_path.dlcc_kg) / given_path.dlcc_kg;
    }
    summary["agreement"] = optimal->agreement.verdict;
    summary["better_optimum_kg"] = Optional(s.better_optimum_kg);
  }
  out["summary"] = summary;
  out["timings"] = {{"given_path_s", timings.given_path_s}};
  if (optimal != nullptr) {
    const engine::StudyTimings& t = optimal->timings;
    out["timings"]["optimal_s"] = timings.optimal_s;
    out["timings"]["starts_s"] = t.starts_s;
    out["timings"]["verification_s"] = t.verification_s;
    out["timings"]["refinement_s"] = t.refinement_s;
    out["timings"]["crosscheck_cold_s"] = t.crosscheck_cold_s;
    out["timings"]["crosscheck_warm_s"] = t.crosscheck_warm_s;
    out["timings"]["mesh_study_s"] = t.mesh_study_s;
  }
  return out;
}

namespace {

json IlpResultSummary(const engine::StartOutcome& s) {
  json out = {{"label", s.spec.label}, {"type", engine::ToString(s.spec.kind)}};
  if (s.spec.kind == engine::StartKind::kPerturbed) {
    out["of"] = engine::ToString(s.spec.base);
    out["seed"] = s.spec.seed;
    out["amplitude_rad"] = s.spec.amplitude_rad;
  }
  if (s.error) {
    out["status"] = "start_failed";
    out["explanation"] = *s.error;
    out["dlcc_kg"] = nullptr;
    return out;
  }
  const engine::IlpResult& r = s.result;
  out["status"] = engine::ToString(r.status);
  out["stopped_by"] = r.stopped_by;
  out["dlcc_kg"] = r.trajectory.m_l;
  out["iterations"] = r.iterations;
  out["time_s"] = r.time_s;
  out["defect"] = r.defect;
  out["max_violation"] = r.max_violation;
  out["worst_constraint"] = r.worst_constraint;
  out["kkt_residual"] = Number(r.kkt_residual);
  int second_order = 0;
  for (const engine::IlpIteration& it : r.history) second_order += it.second_order ? 1 : 0;
  out["second_order_steps"] = second_order;
  out["explanation"] = r.message;
  return out;
}

json History(const engine::IlpResult& r) {
  json out = json::array();
  for (const engine::IlpIteration& it : r.history) {
    out.push_back({{"iteration", it.iteration},
                   {"dlcc_kg", it.m_l},
                   {"step", it.step},
                   {"defect", it.defect},
                   {"trust_radius", it.trust_radius},
                   {"accepted", it.accepted},
                   {"lp_status", engine::ToString(it.lp_status)},
                   {"kkt_residual", Number(it.kkt_residual)},
                   {"second_order", it.second_order},
                   {"corrected", it.corrected},
                   {"qp_status", it.qp_status},
                   {"elapsed_s", it.elapsed_s}});
  }
  return out;
}

// The series of a discrete trajectory (engine::SampleTrajectory): nodes 0..m for states, 0..m-1
// for torques, q'' (= f), the ground force and the ZMP, and the m interval jerks at the interval
// midpoints.
json TrajectoryToJson(const Job& job, const engine::DiscreteTrajectory& t) {
  const engine::TrajectorySeries s = engine::SampleTrajectory(job.model, t);
  json out;
  out["t_s"] = s.t_s;
  out["interval_t_s"] = s.interval_t_s;
  out["q_rad"] = Rows(s.q);
  out["qd_rad_s"] = Rows(s.qd);
  out["qdd_rad_s2"] = Rows(s.qdd);
  out["qddd_rad_s3"] = Rows(s.qddd);
  out["qddd_t_s"] = s.qddd_t_s;
  out["tau_Nm"] = Rows(s.tau);
  out["tau_lower_Nm"] = Rows(s.tau_lower);
  out["tau_upper_Nm"] = Rows(s.tau_upper);
  if (job.model.support) {
    json zmp = json::array();
    for (const double x : s.zmp_x_m) zmp.push_back(Number(x));
    out["zmp_x_m"] = zmp;
    out["ground_force_N"] = s.ground_force_N;
    out["zmp_lower_m"] = s.zmp_lower_m;
    out["zmp_upper_m"] = s.zmp_upper_m;
    out["zmp_lower_by_node_m"] = s.zmp_lower_by_node_m;
    out["zmp_upper_by_node_m"] = s.zmp_upper_by_node_m;
  }
  json ee = json::array();
  for (const Eigen::Vector3d& position : s.ee_m) ee.push_back({position.x(), position.y(), position.z()});
  out["ee_m"] = ee;
  return out;
}

json VerificationToJson(const Job& job, const engine::VerifyResult& v, double tolerance) {
  auto violation = [&](const engine::Violation& w) { return ViolationToJson(job, w); };
  json worst = json::array();
  for (const engine::Violation& w : v.worst) worst.push_back(violation(w));
  json failures = json::array();
  for (const engine::Violation& w : v.failures) failures.push_back(violation(w));
  json out = {{"verified", v.verified()},
              {"integrated", v.integrated()},
              {"tolerance", tolerance},
              {"failures", failures},
              {"message", v.message},
              {"hold", job.optimal.verify_options.hold == engine::TorqueHold::kZeroOrder ? "zoh" : "linear"},
              {"final_state_error", v.final_state_error},
              {"final_q_error_rad", std::vector<double>(v.final_q_error_rad.data(), v.final_q_error_rad.data() + v.final_q_error_rad.size())},
              {"final_qd_error_rad_s", std::vector<double>(v.final_qd_error_rad_s.data(), v.final_qd_error_rad_s.data() + v.final_qd_error_rad_s.size())},
              {"max_violation", v.max_violation.value},
              {"where", v.max_violation.empty() ? json(nullptr) : violation(v.max_violation)},
              {"worst", worst},
              {"integrator", {{"steps", v.steps}, {"rhs_evaluations", v.rhs_evaluations},
                              {"jacobian_evaluations", v.jacobian_evaluations},
                              {"error_test_failures", v.error_test_failures}, {"time_s", v.time_s}}}};
  return out;
}

}  // namespace

json ViolationToJson(const Job& job, const engine::Violation& w) {
  const std::vector<std::string>& joints = job.model.active_joint_names;
  return json{{"constraint", engine::ToString(w.kind)},
              {"joint", w.joint >= 0 && w.joint < static_cast<int>(joints.size()) ? json(joints[w.joint]) : json(nullptr)},
              {"time_s", w.time_s},
              {"side", engine::ToString(w.side)},
              {"value", Number(w.value)},
              {"limit", w.kind == engine::ViolationKind::kFinalState ? json(nullptr) : Number(w.limit)},
              {"description", engine::DescribeViolation(job.model, w)}};
}

json OptimalToJson(const Job& job, const engine::OptimalStudyResult& study) {
  json out;
  out["set_points"] = job.optimal.intervals;
  out["method"] = engine::ToString(job.optimal.ilp.method);
  out["lp"] = engine::ToString(job.optimal.ilp.lp);
  out["assembly"] = engine::ToString(job.optimal.ilp.assembly);
  out["static_bound_kg"] = Optional(study.static_bound_kg);
  json starts = json::array();
  for (const engine::StartOutcome& s : study.starts) starts.push_back(IlpResultSummary(s));
  out["starts"] = starts;
  const engine::Agreement& a = study.agreement;
  out["agreement"] = {{"agreeing", a.agreeing},      {"converged", a.converged},
                      {"total", a.total},            {"best_kg", a.best_kg},
                      {"spread_kg", a.spread_kg},    {"max_distance_rad", a.max_distance_rad},
                      {"agrees", a.agrees},          {"outcomes", a.outcomes},
                      {"tolerance", job.optimal.agreement_tolerance},
                      {"verdict", a.verdict}};
  if (study.best < 0) {
    out["status"] = study.starts.empty() || study.starts.front().error
                        ? "start_failed"
                        : engine::ToString(study.starts.front().result.status);
    out["dlcc_kg"] = nullptr;
    out["explanation"] = study.starts.empty() ? "no starts" :
        (study.starts.front().error ? *study.starts.front().error : study.starts.front().result.message);
    // No start converged: the first start's iterations, so that a user can see how it failed.
    if (!study.starts.empty() && !study.starts.front().error) out["history"] = History(study.starts.front().result);
    return out;
  }
  const engine::IlpResult& best = study.starts[study.best].result;
  out["status"] = engine::ToString(best.status);
  out["dlcc_kg"] = best.trajectory.m_l;
  out["best_start"] = study.starts[study.best].spec.label;
  out["iterations"] = best.iterations;
  out["explanation"] = best.message;
  out["history"] = History(best);
  out["trajectory"] = TrajectoryToJson(job, best.trajectory);
  // Constraints left out of the LP are checked afterwards (the paper's behaviour).
  json post = json::object();
  auto post_check = [&](const char* name, engine::ConstraintSet only) {
    const engine::DiscreteCheck check = engine::CheckDiscrete(job.model, only, best.trajectory);
    post[name] = {{"max_violation", check.max_violation}, {"ok", check.max_violation <= 1e-6},
                  {"where", check.where}};
  };
  engine::ConstraintSet none;
  none.torque_speed = none.joint_limits = false;
  if (job.constraints.zmp && job.optimal.ilp.zmp_mode == engine::RowMode::kPostCheck) {
    engine::ConstraintSet only = none;
    only.zmp = true;
    post_check("zmp", only);
  }
  if (job.constraints.jerk_max_rad_s3 && job.optimal.ilp.jerk_mode == engine::RowMode::kPostCheck) {
    engine::ConstraintSet only = none;
    only.jerk_max_rad_s3 = job.constraints.jerk_max_rad_s3;
    post_check("jerk", only);
  }
  if (!post.empty()) out["post_check"] = post;
  if (study.verification) {
    out["verification"] = VerificationToJson(job, *study.verification, job.optimal.refine_tolerance);
  }
  return out;
}

json RefinedToJson(const Job& job, const engine::RefinedResult& refined,
                   const std::vector<engine::MeshPoint>& mesh_study) {
  const engine::IlpResult& r = refined.result;
  json out;
  // Not "converged" unless the continuous optimum reached refine.tolerance (engine::RefinedStatus).
  out["status"] = engine::RefinedStatus(refined);
  out["ilp_status"] = engine::ToString(r.status);
  out["stopped_by"] = r.stopped_by;
  out["dlcc_kg"] = r.trajectory.m_l;
  out["iterations"] = r.iterations;
  out["rounds"] = refined.rounds;
  out["reached_tolerance"] = refined.reached_tolerance;
  out["added_checks"] = refined.added_checks;
  out["hold"] = job.optimal.refine_ilp.transition.linear() ? "linear" : "zoh";
  out["time_s"] = refined.time_s;
  out["explanation"] = r.message;
  // The refined optimum's largest violation is the continuous verification's (the Euler check
  // of IlpResult::max_violation measures another model), named.
  if (refined.verification && !refined.verification->max_violation.empty()) {
    out["max_violation"] = Number(refined.verification->max_violation.value);
    out["worst_constraint"] = ViolationToJson(job, refined.verification->max_violation);
  } else {
    out["max_violation"] = nullptr;
    out["worst_constraint"] = nullptr;
  }
  if (refined.shooting) {
    const engine::ShootingResult& s = *refined.shooting;
    out["shooting"] = {{"status", engine::ToString(s.status)},
                       {"iterations", s.iterations},
                       {"end_state_error_before", Number(s.initial_error)},
                       {"end_state_error_after", Number(s.final_error)},
                       {"end_state_error_independent", Number(s.independent_error)},
                       {"max_torque_change_of_stall", Number(s.max_torque_change)},
                       {"end_state_sensitivity", Number(s.sensitivity)},
                       {"time_s", s.time_s},
                       {"explanation", s.message}};
  } else {
    out["shooting"] = nullptr;
  }
  out["history"] = History(r);
  if (!mesh_study.empty()) {
    json points = json::array();
    for (const engine::MeshPoint& p : mesh_study) {
      auto optional = [](const std::optional<double>& x) { return x ? json(*x) : json(nullptr); };
      points.push_back({{"set_points", p.intervals},
                        {"euler_dlcc_kg", p.euler_kg},
                        {"euler_status", engine::ToString(p.euler_status)},
                        {"euler_final_state_error", optional(p.euler_final_state_error)},
                        {"refined_dlcc_kg", optional(p.refined_kg)},
                        {"refined_status", p.refined_status ? json(engine::ToString(*p.refined_status)) : json(nullptr)},
                        {"refined_final_state_error", optional(p.refined_final_state_error)},
                        {"reached_tolerance", p.reached_tolerance},
                        {"time_s", p.time_s}});
    }
    out["mesh_study"] = points;
  }
  out["trajectory"] = TrajectoryToJson(job, r.trajectory);
  if (refined.verification) {
    out["final_state_error"] = refined.verification->final_state_error;
    out["verification"] = VerificationToJson(job, *refined.verification, job.optimal.refine_tolerance);
  }
  return out;
}

json CrosscheckToJson(const engine::OptimalStudyResult& study) {
  json out = json::object();
  if (!study.ipopt) return out;
  auto run = [](const engine::IpoptResult& r, double relative) {
    return json{{"dlcc_kg", r.dlcc_kg},   {"status", engine::ToString(r.status)}, {"converged", r.converged()},
                {"iterations", r.iterations}, {"time_s", r.time_s}, {"relative_difference", relative},
                {"message", r.message}};
  };
  const engine::IpoptCrosscheck& c = *study.ipopt;
  out["ipopt"] = run(c.warm, c.warm_relative_difference);
  out["ipopt"]["cold"] = run(c.cold, c.cold_relative_difference);
  return out;
}

std::string TrajectoryCsv(const Job& job, const engine::DiscreteTrajectory& t) {
  const engine::TrajectorySeries s = engine::SampleTrajectory(job.model, t);
  const std::vector<std::string>& joints = job.model.active_joint_names;
  const int m = t.intervals();
  std::ostringstream csv;
  csv.precision(12);
  csv << "t_s";
  const char* columns[][2] = {{"q", "rad"}, {"qd", "rad_s"}, {"qdd", "rad_s2"}, {"tau", "Nm"},
                              {"tau_lower", "Nm"}, {"tau_upper", "Nm"}, {"qddd", "rad_s3"}};
  for (const auto& column : columns) {
    for (const std::string& joint : joints) csv << "," << column[0] << "_" << joint << "_" << column[1];
  }
  const bool zmp = job.model.support.has_value();
  if (zmp) csv << ",ground_force_N,zmp_x_m,zmp_lower_m,zmp_upper_m";
  csv << ",ee_x_m,ee_y_m,ee_z_m\n";
  // Node j's row also carries interval j's values (the last node has no interval: empty).
  for (int j = 0; j <= m; ++j) {
    csv << s.t_s[j];
    for (const auto* series : {&s.q, &s.qd}) {
      for (int i = 0; i < job.model.dof(); ++i) csv << "," << (*series)[j][i];
    }
    for (const auto* series : {&s.qdd, &s.tau, &s.tau_lower, &s.tau_upper, &s.qddd}) {
      for (int i = 0; i < job.model.dof(); ++i) {
        csv << ",";
        if (j < m) csv << (*series)[j][i];
      }
    }
    if (zmp) {
      csv << ",";
      if (j < m) csv << s.ground_force_N[j];
      csv << ",";
      if (j < m && std::isfinite(s.zmp_x_m[j])) csv << s.zmp_x_m[j];
      // The extent of the node's support phase (robot.support_phases), else the stance foot's
      // (the last node's from the model: it starts no interval).
      const double t_j = s.t_s[j];
      csv << "," << (j < m ? s.zmp_lower_by_node_m[j] : job.model.support->LowerX(t_j)) << ","
          << (j < m ? s.zmp_upper_by_node_m[j] : job.model.support->UpperX(t_j));
    }
    csv << "," << s.ee_m[j].x() << "," << s.ee_m[j].y() << "," << s.ee_m[j].z() << "\n";
  }
  return csv.str();
}

std::string OptimalHistoryCsv(const engine::OptimalStudyResult& study) {
  std::ostringstream csv;
  csv.precision(12);
  csv << "start,iteration,dlcc_kg,step,defect,trust_radius,accepted,lp_status\n";
  for (const engine::StartOutcome& s : study.starts) {
    for (const engine::IlpIteration& it : s.result.history) {
      csv << '"' << s.spec.label << '"' << "," << it.iteration << "," << it.m_l << "," << it.step
          << "," << it.defect << "," << it.trust_radius << "," << (it.accepted ? 1 : 0) << ","
          << engine::ToString(it.lp_status) << "\n";
    }
  }
  return csv.str();
}

std::string GivenPathSeriesCsv(const Job& job, const engine::GivenPathResult& r) {
  const engine::GivenPathSeries& s = r.series;
  const std::vector<std::string>& joints = job.model.active_joint_names;
  std::ostringstream csv;
  csv.precision(12);
  csv << "t_s";
  const char* columns[][2] = {{"q", "rad"},      {"qd", "rad_s"},       {"qdd", "rad_s2"},
                              {"qddd", "rad_s3"}, {"tau", "Nm"},        {"tau_lower", "Nm"},
                              {"tau_upper", "Nm"}};
  for (const auto& column : columns) {
    for (const std::string& joint : joints) csv << "," << column[0] << "_" << joint << "_" << column[1];
  }
  const bool zmp = !s.zmp_x_m.empty();
  if (zmp) csv << ",zmp_x_m,zmp_lower_m,zmp_upper_m";
  csv << ",ee_x_m,ee_y_m,ee_z_m\n";
  for (size_t k = 0; k < s.t_s.size(); ++k) {
    csv << s.t_s[k];
    for (const auto* series : {&s.q, &s.qd, &s.qdd, &s.qddd, &s.tau_Nm, &s.tau_lower_Nm, &s.tau_upper_Nm}) {
      for (int j = 0; j < (*series)[k].size(); ++j) csv << "," << (*series)[k][j];
    }
    if (zmp) csv << "," << s.zmp_x_m[k] << "," << s.zmp_lower_m[k] << "," << s.zmp_upper_m[k];
    csv << "," << s.ee_m[k].x() << "," << s.ee_m[k].y() << "," << s.ee_m[k].z() << "\n";
  }
  return csv.str();
}

}  // namespace dlcc::jobs
