#include "jobs/result_json.h"

#include <cmath>
#include <sstream>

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

const char* StatusName(engine::GivenPathResult::Status status) {
  switch (status) {
    case engine::GivenPathResult::Status::kOk:
      return "ok";
    case engine::GivenPathResult::Status::kInfeasibleWithoutPayload:
      return "infeasible_without_payload";
    case engine::GivenPathResult::Status::kPathFailed:
      return "path_failed";
  }
  return "?";
}

}  // namespace

json GivenPathToJson(const Job& job, const engine::GivenPathResult& r) {
  const engine::Model& model = job.model;
  json out;
  out["status"] = StatusName(r.status);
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
  out["explanation"] = r.explanation;
  out["static_capacity_kg"] = Optional(r.static_capacity_kg);
  out["static_capacity"] = {{"start_kg", Optional(r.static_capacity_start_kg)},
                            {"end_kg", Optional(r.static_capacity_end_kg)}};
  out["checks"] = {
      {"joint_limits", {{"ok", r.joint_limits_ok}, {"worst_margin_rad", Optional(r.worst_joint_limit_margin_rad)}}},
      {"jerk", {{"ok", r.jerk_ok}, {"worst_margin_rad_s3", Optional(r.worst_jerk_margin_rad_s3)}}}};
  out["samples"] = r.samples;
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

json ResultToJson(const Job& job, const engine::GivenPathResult& given_path,
                  const Timings& timings) {
  json out;
  out["schema"] = std::string(kResultSchema);
  if (!job.name.empty()) out["job_name"] = job.name;
  out["robot"] = {{"name", job.robot_label},
                  {"active_joints", job.model.active_joint_names},
                  {"dof", job.model.dof()}};
  out["given_path"] = GivenPathToJson(job, given_path);
  out["timings"] = {{"given_path_s", timings.given_path_s}};
  return out;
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
