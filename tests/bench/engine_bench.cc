// Engine benchmarks (results in docs/PERFORMANCE.md):
//   inverse dynamics, the four forward-dynamics Jacobians by Jets, for arm2 and biped10;
//   the given-path DLCC of the arm2 line task with 2001 samples, IK included.
#include <fstream>
#include <sstream>

#include <benchmark/benchmark.h>

#include "engine/dynamics/dynamics.h"
#include "engine/given_path/given_path.h"
#include "engine/model/builders.h"
#include "jobs/job.h"

namespace {

using namespace dlcc;

engine::Model Preset(const char* name) { return *engine::BuildPreset(name); }

void InverseDynamicsBench(benchmark::State& state, const char* preset) {
  const engine::Model model = Preset(preset);
  engine::DynamicsData data(model);
  const int n = model.dof();
  Eigen::VectorXd q = Eigen::VectorXd::Constant(n, 0.3), qd = Eigen::VectorXd::Constant(n, 0.5),
                  qdd = Eigen::VectorXd::Constant(n, 1.0), tau(n);
  for (auto _ : state) {
    engine::InverseDynamics(model, data, q, qd, qdd, 0.5, tau);
    benchmark::DoNotOptimize(tau.data());
  }
}

void JacobiansBench(benchmark::State& state, const char* preset) {
  const engine::Model model = Preset(preset);
  engine::DynamicsData data(model);
  const int n = model.dof();
  Eigen::VectorXd q = Eigen::VectorXd::Constant(n, 0.3), qd = Eigen::VectorXd::Constant(n, 0.5),
                  tau = Eigen::VectorXd::Constant(n, 1.0);
  engine::ForwardDynamicsJacobians jac(n);
  for (auto _ : state) {
    engine::ForwardDynamicsDerivatives(model, data, q, qd, tau, 0.5, &jac);
    benchmark::DoNotOptimize(jac.d_q.data());
  }
}

void GivenPathBench(benchmark::State& state, const char* example) {
  std::ifstream file(std::string(DLCC_EXAMPLES_DIR) + "/valid/" + example);
  std::ostringstream text;
  text << file.rdbuf();
  jobs::DecodeResult decoded = jobs::DecodeJobText(text.str());
  if (!decoded.job) {
    state.SkipWithError("example does not decode");
    return;
  }
  const jobs::Job& job = *decoded.job;
  for (auto _ : state) {
    engine::GivenPathResult result =
        engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
    benchmark::DoNotOptimize(result.dlcc_kg);
  }
}

BENCHMARK_CAPTURE(InverseDynamicsBench, arm2, "arm2");
BENCHMARK_CAPTURE(InverseDynamicsBench, biped10, "biped10");
BENCHMARK_CAPTURE(JacobiansBench, arm2, "arm2");
BENCHMARK_CAPTURE(JacobiansBench, biped10, "biped10");
BENCHMARK_CAPTURE(GivenPathBench, arm2_line_2001, "arm2-line.json")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(GivenPathBench, biped10_line_2001, "biped10-line.json")->Unit(benchmark::kMillisecond);

}  // namespace

