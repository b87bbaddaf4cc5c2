#include "jobs/executor/start_file.h"

#include <unistd.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <sstream>
#include <string_view>

namespace dlcc::jobs {
namespace {

constexpr const char* kSpecSchema = "dlcc.worker-spec/1";
constexpr const char* kStartSchema = "dlcc.start/1";

// Finite numbers as JSON numbers (17 significant digits: they read back exactly); the others,
// which JSON cannot hold, as "nan", "inf", "-inf".
nlohmann::json Num(double x) {
  if (std::isfinite(x)) return x;
  if (std::isnan(x)) return "nan";
  return x > 0 ? "inf" : "-inf";
}

double ReadNum(const nlohmann::json& value) {
  if (value.is_number()) return value.get<double>();
  const std::string text = value.get<std::string>();
  if (text == "inf") return std::numeric_limits<double>::infinity();
  if (text == "-inf") return -std::numeric_limits<double>::infinity();
  if (text == "nan") return std::numeric_limits<double>::quiet_NaN();
  throw std::invalid_argument("not a number: " + text);
}

nlohmann::json Vectors(const std::vector<Eigen::VectorXd>& vectors) {
  nlohmann::json out = nlohmann::json::array();
  for (const Eigen::VectorXd& v : vectors) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index i = 0; i < v.size(); ++i) row.push_back(Num(v[i]));
    out.push_back(std::move(row));
  }
  return out;
}

std::vector<Eigen::VectorXd> ReadVectors(const nlohmann::json& value) {
  std::vector<Eigen::VectorXd> out;
  for (const nlohmann::json& row : value) {
    Eigen::VectorXd v(static_cast<Eigen::Index>(row.size()));
    for (size_t i = 0; i < row.size(); ++i) v[static_cast<Eigen::Index>(i)] = ReadNum(row[i]);
    out.push_back(std::move(v));
  }
  return out;
}

// An iteration record as [iteration, m_l, step, defect, trust radius, LP status, accepted,
// elapsed, KKT residual, second order, QP status, corrected] (the last four since SLQP; a record
// without them reads as before). Throws on a malformed one.
// A status: its word (engine/util/outcome.h), or in a file an older build wrote, the enum's number.
template <typename Status>
Status ReadStatus(const nlohmann::json& value) {
  if (value.is_number_integer()) {
    const int k = value.get<int>();
    if (k < 0 || std::string_view(engine::ToString(static_cast<Status>(k))) == "?") {
      throw std::runtime_error("status " + std::to_string(k) + " out of range");
    }
    return static_cast<Status>(k);
  }
  const std::string word = value.get<std::string>();
  const std::optional<Status> status = engine::ParseStatus<Status>(word);
  if (!status) throw std::runtime_error("unknown status \"" + word + "\"");
  return *status;
}

engine::IlpIteration ReadIteration(const nlohmann::json& it) {
  engine::IlpIteration i;
  i.iteration = it.at(0).get<int>();
  i.m_l = ReadNum(it.at(1));
  i.step = ReadNum(it.at(2));
  i.defect = ReadNum(it.at(3));
  i.trust_radius = ReadNum(it.at(4));
  i.lp_status = ReadStatus<engine::LpStatus>(it.at(5));
  i.accepted = it.at(6).get<bool>();
  i.elapsed_s = ReadNum(it.at(7));
  if (it.size() > 8) {
    i.kkt_residual = ReadNum(it.at(8));
    i.second_order = it.at(9).get<bool>();
    i.qp_status = it.at(10).get<std::string>();
  }
  if (it.size() > 11) i.corrected = it.at(11).get<bool>();
  return i;
}

}  // namespace

nlohmann::json ExactNumber(double x) { return Num(x); }
double ReadExactNumber(const nlohmann::json& value) { return ReadNum(value); }

nlohmann::json TrajectoryToJson(const engine::DiscreteTrajectory& t) {
  return {{"duration_s", Num(t.duration_s)},
          {"m_l", Num(t.m_l)},
          {"q", Vectors(t.q)},
          {"qd", Vectors(t.qd)},
          {"tau", Vectors(t.tau)}};
}

engine::DiscreteTrajectory TrajectoryFromJson(const nlohmann::json& t) {
  engine::DiscreteTrajectory out;
  out.duration_s = ReadNum(t.at("duration_s"));
  out.m_l = ReadNum(t.at("m_l"));
  out.q = ReadVectors(t.at("q"));
  out.qd = ReadVectors(t.at("qd"));
  out.tau = ReadVectors(t.at("tau"));
  return out;
}

nlohmann::json IterationToJson(const engine::IlpIteration& it) {
  return {it.iteration,   Num(it.m_l),          Num(it.step),     Num(it.defect),
          Num(it.trust_radius), engine::ToString(it.lp_status), it.accepted, Num(it.elapsed_s),
          Num(it.kkt_residual), it.second_order,    it.qp_status, it.corrected};
}

std::optional<engine::IlpIteration> IterationFromJson(const nlohmann::json& value) {
  try {
    return ReadIteration(value);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

nlohmann::json WorkerSpecToJson(const WorkerSpec& spec) {
  return {{"schema", kSpecSchema}, {"job", spec.job}, {"m_l_guess", Num(spec.m_l_guess)}};
}

std::optional<WorkerSpec> WorkerSpecFromJson(const nlohmann::json& value, std::string* error) {
  if (!value.is_object() || value.value("schema", "") != kSpecSchema || !value.contains("job") ||
      !value.contains("m_l_guess")) {
    *error = std::string("not a ") + kSpecSchema + " document";
    return std::nullopt;
  }
  try {
    return WorkerSpec{value["job"], ReadNum(value["m_l_guess"])};
  } catch (const std::exception& e) {
    *error = std::string("m_l_guess: ") + e.what();
    return std::nullopt;
  }
}

nlohmann::json StartOutcomeToJson(const engine::StartOutcome& outcome) {
  const engine::IlpResult& r = outcome.result;
  nlohmann::json history = nlohmann::json::array();
  for (const engine::IlpIteration& it : r.history) history.push_back(IterationToJson(it));
  return {{"schema", kStartSchema},
          {"label", outcome.spec.label},
          {"error", outcome.error ? nlohmann::json(*outcome.error) : nlohmann::json(nullptr)},
          {"status", engine::ToString(r.status)},
          {"stopped_by", r.stopped_by},
          {"message", r.message},
          {"trajectory", TrajectoryToJson(r.trajectory)},
          {"iterations", r.iterations},
          {"history", history},
          {"defect", Num(r.defect)},
          {"max_violation", Num(r.max_violation)},
          {"worst_constraint", r.worst_constraint},
          {"kkt_residual", Num(r.kkt_residual)},
          {"time_s", Num(r.time_s)}};
}

std::optional<engine::StartOutcome> StartOutcomeFromJson(const nlohmann::json& value,
                                                         std::string* error) {
  if (!value.is_object() || value.value("schema", "") != kStartSchema) {
    *error = std::string("not a ") + kStartSchema + " document";
    return std::nullopt;
  }
  try {
    engine::StartOutcome outcome;
    if (value.at("error").is_string()) outcome.error = value["error"].get<std::string>();
    engine::IlpResult& r = outcome.result;
    r.status = ReadStatus<engine::IlpStatus>(value.at("status"));
    r.stopped_by = value.at("stopped_by").get<std::string>();
    r.message = value.at(value.contains("message") ? "message" : "explanation").get<std::string>();  // "explanation" before the outcome shape
    r.trajectory = TrajectoryFromJson(value.at("trajectory"));
    r.iterations = value.at("iterations").get<int>();
    for (const nlohmann::json& it : value.at("history")) r.history.push_back(ReadIteration(it));
    r.defect = ReadNum(value.at("defect"));
    r.max_violation = ReadNum(value.at("max_violation"));
    r.worst_constraint = value.at("worst_constraint").get<std::string>();
    if (value.contains("kkt_residual")) r.kkt_residual = ReadNum(value.at("kkt_residual"));
    r.time_s = ReadNum(value.at("time_s"));
    return outcome;
  } catch (const std::exception& e) {
    *error = std::string("malformed ") + kStartSchema + " document: " + e.what();
    return std::nullopt;
  }
}

bool WriteFileAtomically(const std::filesystem::path& path, const std::string& text,
                         std::string* error) {
  std::filesystem::path temporary = path;
  temporary += ".tmp-" + std::to_string(getpid());
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    if (!out) {
      *error = "cannot write " + temporary.string();
      std::error_code ignored;
      std::filesystem::remove(temporary, ignored);
      return false;
    }
  }
  std::error_code failed;
  std::filesystem::rename(temporary, path, failed);
  if (failed) {
    *error = "cannot rename " + temporary.string() + ": " + failed.message();
    std::filesystem::remove(temporary, failed);
    return false;
  }
  return true;
}

std::optional<nlohmann::json> ReadJsonFile(const std::filesystem::path& path, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = "cannot read " + path.string();
    return std::nullopt;
  }
  std::ostringstream text;
  text << in.rdbuf();
  nlohmann::json value = nlohmann::json::parse(text.str(), nullptr, false);
  if (value.is_discarded()) {
    *error = path.string() + " is not JSON";
    return std::nullopt;
  }
  return value;
}

}  // namespace dlcc::jobs
