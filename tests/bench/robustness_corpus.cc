// The robustness corpus (tests/corpus/robustness_corpus.h) for the record in docs/PERFORMANCE.md:
// every case solved with the paper's pure ILP (method ilp) and with SLQP (the default), and per
// method how the starts ended, LPs and time per start (median, max), and how many cases had all
// their starts agree or end at a certified local optimum.
//
//   build/tests/robustness_corpus [STRIDE] [THREADS]   # every STRIDE-th case (default 1: all)
//   build/tests/robustness_corpus STRIDE THREADS ipopt # the Ipopt cross-check instead
//   build/tests/robustness_corpus STRIDE THREADS slqp  # one method alone (ilp or slqp)
//   build/tests/robustness_corpus 1 2 slqp "biped10-line m=40"  # only the cases named *...*
//
// A case passes when each of its starts converged within 30 LPs and agrees with the best (or is a
// local optimum with a KKT residual <= 1e-6), ended unbounded, or ended infeasible while no start
// of the case converged (a start that calls a problem infeasible that another start solved fails
// it). Prints one line per case that did not pass and one per start of it, then the table. With
// `ipopt`: SLQP with the study's Ipopt cross-check on (cold from the given-path start, warm from
// the ILP's optimum, both with the exact Hessian), a line per case and a table of how often Ipopt
// cold converged where the ILP did, and agreed to 1e-6 with the ILP's best or another converged
// start (a second local optimum that both methods find).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "tests/corpus/robustness_corpus.h"

namespace {

using namespace dlcc;

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

struct Tally {
  std::map<std::string, int> statuses;
  std::vector<double> lps, times;  // converged starts
  int cases = 0, agreeing_cases = 0, starts = 0;
  double wall_s = 0.0;
};

}  // namespace

int IpoptCrosscheck(const std::vector<testing_support::CorpusCase>& corpus, int threads) {
  int solved = 0, cold_converged = 0, cold_agrees = 0, warm_converged = 0, warm_agrees = 0;
  std::vector<double> cold_iterations, cold_times, differences;
  for (testing_support::CorpusCase c : corpus) {
    c.job.optimal.ipopt_crosscheck = true;
    const testing_support::CaseResult r = testing_support::RunCorpusCase(c, engine::IlpMethod::kSlqp, threads);
    if (r.study.best < 0 || !r.study.ipopt) {
      std::printf("%-60s no converged start: no cross-check\n", c.name.c_str());
      continue;
    }
    ++solved;
    const engine::IpoptCrosscheck& x = *r.study.ipopt;
    // Agrees: with the best start's payload, or with any converged start's (the same local optimum).
    auto agrees = [&](const engine::IpoptResult& ipopt) {
      if (!ipopt.converged()) return false;
      for (const engine::StartOutcome& s : r.study.starts) {
        if (!s.error && s.result.status == engine::IlpStatus::kConverged &&
            std::abs(ipopt.dlcc_kg - s.result.trajectory.m_l) <= 1e-6 * std::max(1.0, std::abs(s.result.trajectory.m_l))) {
          return true;
        }
      }
      return false;
    };
    const double best = r.study.starts[r.study.best].result.trajectory.m_l;
    cold_converged += x.cold.converged();
    warm_converged += x.warm.converged();
    cold_agrees += agrees(x.cold);
    warm_agrees += agrees(x.warm);
    if (x.cold.converged()) {
      cold_iterations.push_back(x.cold.iterations);
      cold_times.push_back(x.cold.time_s);
      differences.push_back(std::abs(x.cold.dlcc_kg - best) / std::max(1.0, best));
    }
    std::printf("%-60s ILP %.9f kg | cold %-15s %4d it %.9f kg%s | warm %-10s %3d it%s\n", c.name.c_str(), best,
                engine::ToString(x.cold.status), x.cold.iterations, x.cold.dlcc_kg, agrees(x.cold) ? " agrees" : "",
                engine::ToString(x.warm.status), x.warm.iterations, agrees(x.warm) ? " agrees" : "");
  }
  std::printf("\n| cases with a converged ILP start | Ipopt cold converged | cold agrees (1e-6) | warm converged | warm agrees | cold iterations, median / max | cold time, median / max |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  std::printf("| %d | %d | %d | %d | %d | %.0f / %.0f | %.2f / %.2f s |\n", solved, cold_converged, cold_agrees,
              warm_converged, warm_agrees, Median(cold_iterations),
              cold_iterations.empty() ? 0.0 : *std::max_element(cold_iterations.begin(), cold_iterations.end()),
              Median(cold_times), cold_times.empty() ? 0.0 : *std::max_element(cold_times.begin(), cold_times.end()));
  return 0;
}

int main(int argc, char** argv) {
  const int stride = argc > 1 ? std::max(1, std::atoi(argv[1])) : 1;
  const int threads = argc > 2 ? std::max(1, std::atoi(argv[2])) : 2;
  // The third argument, when it is a mode: `ipopt`, or one method alone (`ilp` or `slqp`).
  const std::string mode = argc > 3 ? argv[3] : "";
  const bool ipopt = mode == "ipopt";
  const bool one_method = mode == "ilp" || mode == "slqp";
  const int next = 3 + (ipopt || one_method);
  // The argument after it: only the cases whose name contains it.
  const std::string only = argc > next ? argv[next] : "";
  std::vector<testing_support::CorpusCase> corpus = testing_support::RobustnessCorpus(stride);
  std::erase_if(corpus, [&](const testing_support::CorpusCase& c) { return c.name.find(only) == std::string::npos; });
  std::printf("%zu cases (every %d-th%s%s), %d threads\n", corpus.size(), stride, only.empty() ? "" : " named *",
              only.empty() ? "" : (only + "*").c_str(), threads);
  if (ipopt) return IpoptCrosscheck(corpus, threads);
  std::map<std::string, Tally> tallies;
  for (const engine::IlpMethod method : {engine::IlpMethod::kSlp, engine::IlpMethod::kSlqp}) {
    if (one_method && mode != engine::ToString(method)) continue;
    Tally& t = tallies[engine::ToString(method)];
    for (const testing_support::CorpusCase& c : corpus) {
      const testing_support::CaseResult r = testing_support::RunCorpusCase(c, method, threads);
      t.wall_s += r.time_s;
      ++t.cases;
      bool pass = true;
      for (size_t k = 0; k < r.study.starts.size(); ++k) {
        const engine::StartOutcome& s = r.study.starts[k];
        ++t.starts;
        const std::string status = s.error ? "start_failed" : engine::ToString(s.result.status);
        ++t.statuses[status];
        if (status == "converged") {
          t.lps.push_back(s.result.iterations);
          t.times.push_back(s.result.time_s);
          if (s.result.iterations > 30) pass = false;
          const std::string& outcome = r.study.agreement.outcomes[k];
          if (outcome != "agrees" && !(outcome == "local_optimum" && s.result.kkt_residual <= 1e-6)) pass = false;
        } else if (status != "infeasible" && status != "unbounded" && status != "start_failed") {
          pass = false;
        } else if (status == "infeasible" && r.study.best >= 0) {
          pass = false;  // infeasible from this start, while another start found a feasible optimum
        }
      }
      if (pass) ++t.agreeing_cases;
      if (!pass) {
        std::printf("%-5s %-60s %s\n", engine::ToString(method), c.name.c_str(), r.study.agreement.verdict.c_str());
        for (const engine::StartOutcome& s : r.study.starts) {
          if (s.error) continue;
          std::printf("      start %-36s %-15s %3d LPs  %.9f kg  KKT %.2e  stopped by %s\n", s.spec.label.c_str(),
                      engine::ToString(s.result.status), s.result.iterations, s.result.trajectory.m_l,
                      s.result.kkt_residual, s.result.stopped_by.c_str());
        }
      }
    }
  }
  std::printf("\n| method | cases passing | starts | converged | infeasible | unbounded | iteration_limit | other | LPs per converged start, median / max | time per converged start, median / max | wall |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& entry : tallies) {  // not a structured binding: clang cannot capture one in a lambda
    const std::string& name = entry.first;
    const auto& t = entry.second;
    int other = t.starts;
    for (const char* s : {"converged", "infeasible", "unbounded", "iteration_limit"}) {
      other -= t.statuses.count(s) ? t.statuses.at(s) : 0;
    }
    auto count = [&](const char* s) { return t.statuses.count(s) ? t.statuses.at(s) : 0; };
    std::printf("| %s | %d of %d | %d | %d | %d | %d | %d | %d | %.0f / %.0f | %.1f / %.1f ms | %.0f s |\n", name.c_str(),
                t.agreeing_cases, t.cases, t.starts, count("converged"), count("infeasible"), count("unbounded"),
                count("iteration_limit"), other, Median(t.lps),
                t.lps.empty() ? 0.0 : *std::max_element(t.lps.begin(), t.lps.end()), 1e3 * Median(t.times),
                t.times.empty() ? 0.0 : 1e3 * *std::max_element(t.times.begin(), t.times.end()), t.wall_s);
  }
  return 0;
}
