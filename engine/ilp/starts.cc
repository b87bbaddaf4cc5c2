#include "engine/ilp/starts.h"

#include <cmath>
#include <random>
#include <sstream>

#include "engine/dynamics/dynamics.h"

namespace dlcc::engine {
namespace {

// Joint states of a start at the Euler nodes.
std::optional<PathFailure> Nodes(const Model& model, const Task& task, const StartSpec& spec,
                                 StartKind kind, int intervals, std::vector<JointState>* nodes) {
  JointTrajectory path(model, task);
  std::vector<JointState> along;
  if (auto failure = path.Sample(intervals + 1, &along)) return failure;
  if (kind == StartKind::kGivenPath) {
    *nodes = std::move(along);
    return std::nullopt;
  }
  if (kind == StartKind::kIpoptCold) {
    PathFailure failure;
    failure.message = "a start from the Ipopt cross-check's optimum is made by the study, not sampled";
    return failure;
  }
  if (kind == StartKind::kExplicit) {
    constexpr double kEndTolerance_rad = 1e-6;
    const auto& samples = spec.samples_rad;
    for (int end = 0; end < 2; ++end) {
      const Eigen::VectorXd& given = end == 0 ? samples.front() : samples.back();
      const Eigen::VectorXd& task_q = end == 0 ? along.front().q : along.back().q;
      if ((given - task_q).cwiseAbs().maxCoeff() > kEndTolerance_rad) {
        PathFailure failure;
        failure.t_s = end == 0 ? 0.0 : task.duration_s;
        std::ostringstream text;
        text.precision(10);
        text << "the explicit start must " << (end == 0 ? "begin" : "end")
             << " at the task's configuration q = [" << task_q.transpose() << "] rad, not ["
             << given.transpose() << "]";
        failure.message = text.str();
        return failure;
      }
    }
    Task joint_task = task;
    joint_task.space = Task::Space::kJoint;
    joint_task.path = Curve::Spline(samples);
    JointTrajectory joint_path(model, joint_task);
    return joint_path.Sample(intervals + 1, nodes);
  }
  // Straight line in joint space between the path's end configurations, same time law.
  const Eigen::VectorXd q0 = along.front().q, dq = along.back().q - along.front().q;
  nodes->resize(intervals + 1);
  for (int j = 0; j <= intervals; ++j) {
    const double t = task.duration_s * j / intervals;
    const TimeLawValue law = EvaluateTimeLaw(task.time_law, t, task.duration_s);
    JointState& s = (*nodes)[j];
    s.t_s = t;
    s.q = q0 + law.s * dq;
    s.qd = law.s_t * dq;
    s.qdd = law.s_tt * dq;
    s.qddd = law.s_ttt * dq;
  }
  return std::nullopt;
}

}  // namespace

const char* ToString(StartKind kind) {
  switch (kind) {
    case StartKind::kGivenPath:
      return "given_path";
    case StartKind::kJointLine:
      return "joint_line";
    case StartKind::kPerturbed:
      return "perturbed";
    case StartKind::kExplicit:
      return "explicit";
    case StartKind::kIpoptCold:
      return "ipopt_cold";
  }
  return "?";
}

std::vector<StartSpec> DefaultStarts() {
  std::vector<StartSpec> starts(4);
  starts[0].kind = StartKind::kGivenPath;
  starts[0].label = "given_path";
  starts[1].kind = StartKind::kJointLine;
  starts[1].label = "joint_line";
  starts[2].kind = StartKind::kPerturbed;
  starts[2].base = StartKind::kGivenPath;
  starts[2].seed = 1;
  starts[2].label = "perturbed(given_path, seed 1)";
  starts[3].kind = StartKind::kPerturbed;
  starts[3].base = StartKind::kJointLine;
  starts[3].seed = 2;
  starts[3].label = "perturbed(joint_line, seed 2)";
  return starts;
}

std::optional<PathFailure> MakeStart(const Model& model, const Task& task, const StartSpec& spec,
                                     int intervals, double m_l_guess, DiscreteTrajectory* out) {
  const int n = model.dof();
  std::vector<JointState> nodes;
  const StartKind kind = spec.kind == StartKind::kPerturbed ? spec.base : spec.kind;
  if (auto failure = Nodes(model, task, spec, kind, intervals, &nodes)) return failure;
  if (spec.kind == StartKind::kPerturbed) {
    // delta q = a xi_i sin^2(pi t / T): zero with zero velocity at both ends.
    std::mt19937_64 rng(spec.seed);
    std::normal_distribution<double> normal(0.0, 1.0);
    Eigen::VectorXd xi(n);
    for (int i = 0; i < n; ++i) xi[i] = spec.amplitude_rad * normal(rng);
    const double w = M_PI / task.duration_s;
    for (JointState& s : nodes) {
      const double phase = w * s.t_s;
      s.q += xi * std::pow(std::sin(phase), 2);
      s.qd += xi * (w * std::sin(2.0 * phase));
      s.qdd += xi * (2.0 * w * w * std::cos(2.0 * phase));
    }
  }
  DynamicsData data(model);
  out->duration_s = task.duration_s;
  out->m_l = m_l_guess;
  out->q.resize(intervals + 1);
  out->qd.resize(intervals + 1);
  out->tau.assign(intervals, Eigen::VectorXd(n));
  for (int j = 0; j <= intervals; ++j) {
    out->q[j] = nodes[j].q;
    out->qd[j] = nodes[j].qd;
    data.SetTime(model, j * out->step_s());
    if (j < intervals) InverseDynamics(model, data, nodes[j].q, nodes[j].qd, nodes[j].qdd, m_l_guess, out->tau[j]);
  }
  // The ends are exactly at rest.
  out->qd.front().setZero();
  out->qd.back().setZero();
  return std::nullopt;
}

}  // namespace dlcc::engine
