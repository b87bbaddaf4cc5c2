// Optimal-trajectory benchmarks (results in docs/PERFORMANCE.md):
//   one ILP start to convergence on the arm2 line task at m = 40;
//   scaling in m for the sparse and condensed assemblies, arm2 and the 6-joint URDF arm (3 active);
//   Ipopt on the same discrete problem, cold and warm;
//   8 starts on 1 and on 2 threads.
#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>

#include <benchmark/benchmark.h>

#include "engine/dynamics/dynamics.h"
#include "engine/given_path/given_path.h"
#include "engine/ilp/ilp.h"
#include "engine/ilp/starts.h"
#include "engine/nlp/ipopt_crosscheck.h"
#include "engine/study/optimal_study.h"
#include "jobs/job.h"

namespace {

using namespace dlcc;

const jobs::Job& Example(const std::string& name) {
  static std::map<std::string, jobs::Job> cache;
  auto it = cache.find(name);
  if (it == cache.end()) {
    std::ifstream file(std::string(DLCC_EXAMPLES_DIR) + "/valid/" + name);
    std::ostringstream text;
    text << file.rdbuf();
    it = cache.emplace(name, std::move(*jobs::DecodeJobText(text.str()).job)).first;
  }
  return it->second;
}

engine::DiscreteTrajectory Start(const jobs::Job& job, int m, engine::StartKind kind) {
  const auto given = engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
  engine::StartSpec spec;
  spec.kind = kind;
  engine::DiscreteTrajectory start;
  engine::MakeStart(job.model, job.task, spec, m, given.dlcc_kg, &start);
  return start;
}

void RunIlp(benchmark::State& state, const char* example, engine::Assembly assembly) {
  const jobs::Job& job = Example(example);
  const int m = static_cast<int>(state.range(0));
  const engine::DiscreteTrajectory start = Start(job, m, engine::StartKind::kGivenPath);
  engine::IlpOptions options;
  options.assembly = assembly;
  // The static bound of Eq. (34), as the study and dlcc solve use it.
  engine::DynamicsData data(job.model);
  options.static_bound_kg = std::min(engine::StaticCapacity(job.model, data, start.q.front(), 0.0),
                                     engine::StaticCapacity(job.model, data, start.q.back(), start.duration_s));
  int iterations = 0;
  double m_l = 0.0;
  for (auto _ : state) {
    const engine::IlpResult result = engine::SolveIlp(job.model, job.constraints, options, start);
    iterations = result.iterations;
    m_l = result.trajectory.m_l;
    if (result.status != engine::IlpStatus::kConverged) state.SkipWithError("did not converge");
  }
  state.counters["LPs"] = iterations;
  state.counters["dlcc_kg"] = m_l;
}

void Sparse_arm2(benchmark::State& s) { RunIlp(s, "arm2-line.json", engine::Assembly::kSparse); }
void Condensed_arm2(benchmark::State& s) { RunIlp(s, "arm2-line.json", engine::Assembly::kCondensed); }
void Sparse_arm6(benchmark::State& s) { RunIlp(s, "urdf-arm6-line.json", engine::Assembly::kSparse); }
void Condensed_arm6(benchmark::State& s) { RunIlp(s, "urdf-arm6-line.json", engine::Assembly::kCondensed); }

BENCHMARK(Sparse_arm2)->Arg(20)->Arg(40)->Arg(80)->Arg(160)->Arg(320)->Arg(640)->Arg(1280)
    ->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(Condensed_arm2)->Arg(20)->Arg(40)->Arg(80)->Arg(160)->Arg(320)
    ->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(Sparse_arm6)->Arg(20)->Arg(40)->Arg(80)->Arg(160)->Arg(320)
    ->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(Condensed_arm6)->Arg(20)->Arg(40)->Arg(80)->Arg(160)
    ->Unit(benchmark::kMillisecond)->Iterations(3);

void Ipopt(benchmark::State& state, const char* example, bool warm) {
  const jobs::Job& job = Example(example);
  engine::DiscreteTrajectory start = Start(job, 40, engine::StartKind::kGivenPath);
  engine::IlpOptions options;
  if (warm) start = engine::SolveIlp(job.model, job.constraints, options, start).trajectory;
  double m_l = 0.0;
  int iterations = 0;
  for (auto _ : state) {
    const engine::IpoptResult r = engine::SolveWithIpopt(job.model, job.constraints, options, start);
    m_l = r.dlcc_kg;
    iterations = r.iterations;
  }
  state.counters["iterations"] = iterations;
  state.counters["dlcc_kg"] = m_l;
}
BENCHMARK_CAPTURE(Ipopt, arm2_line_cold, "arm2-line.json", false)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(Ipopt, arm2_line_warm, "arm2-line.json", true)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(Ipopt, biped10_line_cold, "biped10-line.json", false)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(Ipopt, biped10_line_warm, "biped10-line.json", true)->Unit(benchmark::kMillisecond)->Iterations(3);

void EightStarts(benchmark::State& state) {
  const jobs::Job& job = Example("biped10-line.json");
  const auto given = engine::SolveGivenPath(job.model, job.task, job.constraints, job.given_path);
  engine::OptimalStudyOptions options;
  options.ipopt_crosscheck = false;
  options.refine = false;  // serial stages after the starts; this measures the parallel part
  options.verify = false;
  options.starts.clear();
  for (int k = 0; k < 8; ++k) {
    engine::StartSpec spec;
    spec.kind = engine::StartKind::kPerturbed;
    spec.base = k % 2 == 0 ? engine::StartKind::kGivenPath : engine::StartKind::kJointLine;
    spec.seed = static_cast<std::uint64_t>(k + 1);
    spec.label = "start " + std::to_string(k);
    options.starts.push_back(spec);
  }
  const engine::Executor executor = engine::ThreadExecutor(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    const auto study = engine::RunOptimalStudy(job.model, job.task, job.constraints, options,
                                               given.dlcc_kg, executor);
    benchmark::DoNotOptimize(study.best);
  }
}
BENCHMARK(EightStarts)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(5)->UseRealTime();

}  // namespace

