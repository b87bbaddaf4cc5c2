// The public robustness corpus of the optimal-trajectory ILP: the shipped examples' robots and
// tasks (arm2, the biped10 preset, the 6-joint URDF arm, planar chains with and without a support),
// varied over the set points m in {20, 40, 80, 160}, the ZMP rows (on and off where there is a
// support), a jerk limit (on and off), the static bound (on and off), the duration (comfortable,
// 0.75 and 0.6 of it, towards the feasibility limit) and the LP backend (CLP, GLPK). Each case
// runs the default four starts with neither verification, refinement nor cross-check: what is
// judged is how the starts end and whether they agree (tests/corpus/robustness_test.cc), and how
// many LPs that takes (tests/bench/robustness_corpus.cc, docs/PERFORMANCE.md).
// Test support, header only; needs DLCC_EXAMPLES_DIR.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "engine/given_path/given_path.h"
#include "engine/study/optimal_study.h"
#include "jobs/job.h"

namespace dlcc::testing_support {

struct CorpusCase {
  std::string name;
  jobs::Job job;
};

inline jobs::Job CorpusExample(const std::string& name) {
  std::ifstream file(std::filesystem::path(DLCC_EXAMPLES_DIR) / "valid" / (name + ".json"));
  std::ostringstream text;
  text << file.rdbuf();
  jobs::DecodeResult decoded = jobs::DecodeJobText(text.str());
  if (!decoded.job) {
    std::fprintf(stderr, "corpus: example %s does not decode\n", name.c_str());
    std::abort();
  }
  return std::move(*decoded.job);
}

// Every combination (full), or every `stride`-th of them, in a fixed order.
inline std::vector<CorpusCase> RobustnessCorpus(int stride = 1) {
  const std::vector<std::string> examples = {"arm2-line",        "arm2-circle",  "biped10-line",
                                             "biped10-circle",   "planar-chain-arm", "urdf-arm6-line",
                                             "planar-chain-waypoints", "joint-path"};
  std::vector<CorpusCase> corpus;
  int index = 0;
  for (const std::string& example : examples) {
    const jobs::Job base = CorpusExample(example);
    const bool support = base.model.support.has_value();
    for (const int m : {20, 40, 80, 160}) {
      for (const bool zmp : support ? std::vector<bool>{true, false} : std::vector<bool>{false}) {
        for (const bool jerk : {true, false}) {
          for (const bool static_bound : {true, false}) {
            for (const double factor : {1.0, 0.75, 0.6}) {
              for (const engine::LpBackend lp : {engine::LpBackend::kClp, engine::LpBackend::kGlpk}) {
                if (index++ % stride != 0) continue;
                CorpusCase c;
                c.job = base;
                jobs::Job& job = c.job;
                job.optimal.intervals = m;
                job.constraints.zmp = zmp;
                if (jerk && !job.constraints.jerk_max_rad_s3) {
                  job.constraints.jerk_max_rad_s3 = Eigen::VectorXd::Constant(job.model.dof(), 100.0);
                }
                if (!jerk) job.constraints.jerk_max_rad_s3.reset();
                job.optimal.static_bound = static_bound;
                job.task.duration_s *= factor;
                job.optimal.ilp.lp = lp;
                job.optimal.verify = false;
                job.optimal.refine = false;
                job.optimal.ipopt_crosscheck = false;
                std::ostringstream name;
                name << example << " m=" << m << (support ? (zmp ? " zmp" : " no-zmp") : "")
                     << (jerk ? " jerk" : " no-jerk") << (static_bound ? " static" : " no-static") << " T*"
                     << factor << " " << engine::ToString(lp);
                c.name = name.str();
                corpus.push_back(std::move(c));
              }
            }
          }
        }
      }
    }
  }
  return corpus;
}

struct CaseResult {
  engine::OptimalStudyResult study;
  double given_path_kg = 0.0;
  double time_s = 0.0;
};

inline CaseResult RunCorpusCase(const CorpusCase& c, engine::IlpMethod method, int threads = 2) {
  CaseResult out;
  const auto began = std::chrono::steady_clock::now();
  const engine::GivenPathResult given =
      engine::SolveGivenPath(c.job.model, c.job.task, c.job.constraints, c.job.given_path);
  out.given_path_kg = given.dlcc_kg;
  engine::OptimalStudyOptions options = c.job.optimal;
  options.ilp.method = method;
  out.study = engine::RunOptimalStudy(c.job.model, c.job.task, c.job.constraints, options, given.dlcc_kg,
                                      engine::ThreadExecutor(threads));
  out.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  return out;
}

}  // namespace dlcc::testing_support
