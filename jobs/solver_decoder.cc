#include "jobs/solver_decoder.h"

#include <set>

namespace dlcc::jobs::internal {
namespace {


engine::StartKind StartKindOf(const std::string& name) {
  if (name == "joint_line") return engine::StartKind::kJointLine;
  if (name == "perturbed") return engine::StartKind::kPerturbed;
  if (name == "explicit") return engine::StartKind::kExplicit;
  return engine::StartKind::kGivenPath;
}

// explicit start: "q_rad", 2..1000 joint vectors of one length, no two consecutive equal.
void ReadSamples(ObjectReader& r, engine::StartSpec* spec, Problems* problems) {
  const Json* list = r.Get("q_rad", true);
  if (list == nullptr) return;
  const std::string pointer = r.PointerTo("q_rad");
  if (!list->is_array() || list->size() < 2 || list->size() > 1000) {
    problems->Add(pointer, list->is_array() ? "size" : "type",
                  "must be an array of 2 to 1000 joint vectors");
    return;
  }
  for (size_t i = 0; i < list->size(); ++i) {
    const std::string item = JoinPointer(pointer, i);
    auto numbers = AsNumbers((*list)[i], item, 1, 12, std::nullopt, std::nullopt, problems);
    if (!numbers) continue;
    Eigen::VectorXd q = Eigen::Map<Eigen::VectorXd>(numbers->data(), numbers->size());
    if (!spec->samples_rad.empty() && q.size() != spec->samples_rad.front().size()) {
      problems->Add(item, "size_mismatch", "has " + std::to_string(q.size()) +
                                               " angles, the first sample " +
                                               std::to_string(spec->samples_rad.front().size()));
      continue;
    }
    if (!spec->samples_rad.empty() && (q - spec->samples_rad.back()).norm() == 0.0) {
      problems->Add(item, "order", "repeats the previous sample");
      continue;
    }
    spec->samples_rad.push_back(q);
  }
}

// The problem of a count over the limit that applies here, with the limit's name.
void OverLimit(Problems* problems, const std::string& pointer, int limit, std::string_view what,
               std::string_view key, const std::string& got) {
  problems->Add(pointer, "over_limit",
                "at most " + std::to_string(limit) + " " + std::string(what) + " allowed here (" +
                    std::string(key) + "), got " + got);
}

}  // namespace

void ReadDiscretization(const Json& value, const JobLimits& limits, Job* job, Problems* problems) {
  ObjectReader d(value, "/discretization", problems);
  const Json* m = d.Get("set_points", false);
  if (m != nullptr && m->is_number_integer() && m->get<double>() > limits.max_set_points) {
    OverLimit(problems, d.PointerTo("set_points"), limits.max_set_points, "set points are",
              "max_set_points", m->dump());
  } else if (auto n = d.Integer("set_points", false, 2, limits.max_set_points)) {
    job->optimal.intervals = *n;
  }
  d.Finish();
}

void ReadSolver(const Json& value, const JobLimits& limits, Job* job, Problems* problems) {
  ObjectReader s(value, "/solver", problems);
  if (auto enabled = s.Bool("enabled", false)) job->optimal_enabled = *enabled;
  engine::IlpOptions& ilp = job->optimal.ilp;
  if (auto v = s.Integer("max_iterations", false, 1, 1000)) ilp.max_iterations = *v;
  if (auto v = s.Number("tolerance", false, Bound{0.0, true}, Bound{1e-2})) ilp.tolerance = *v;
  if (auto v = s.Number("kkt_tolerance", false, Bound{0.0, true}, Bound{1.0})) ilp.kkt_tolerance = *v;
  if (auto v = s.Number("time_limit_s", false, Bound{0.0, true}, Bound{86400.0})) ilp.time_limit_s = *v;
  if (auto v = s.Enum("lp", false, {"clp", "glpk"})) {
    ilp.lp = *v == "clp" ? engine::LpBackend::kClp : engine::LpBackend::kGlpk;
  }
  if (auto v = s.Enum("method", false, {"slqp", "ilp"})) {
    ilp.method = *v == "slqp" ? engine::IlpMethod::kSlqp : engine::IlpMethod::kSlp;
  }
  if (auto v = s.Enum("assembly", false, {"sparse", "condensed"})) {
    ilp.assembly = *v == "sparse" ? engine::Assembly::kSparse : engine::Assembly::kCondensed;
  }
  if (auto v = s.Integer("threads", false, 1, 64)) job->threads = *v;
  if (auto v = s.Bool("ipopt_crosscheck", false)) job->optimal.ipopt_crosscheck = *v;
  if (auto v = s.Bool("ipopt_seeded_start", false)) job->optimal.ipopt_seeded_start = *v;
  if (auto v = s.Number("agreement_tolerance", false, Bound{0.0, true}, Bound{0.5})) {
    job->optimal.agreement_tolerance = *v;
  }
  if (const Json* starts = s.Get("starts", false)) {
    const std::string pointer = s.PointerTo("starts");
    if (!starts->is_array()) {
      problems->Add(pointer, "type", "must be an array of starts, got " + TypeName(*starts));
    } else if (starts->empty()) {
      problems->Add(pointer, "size", "must have at least one start");
    } else if (starts->size() > static_cast<size_t>(limits.max_starts)) {
      OverLimit(problems, pointer, limits.max_starts, "starts are", "max_starts",
                std::to_string(starts->size()));
    } else {
      std::vector<engine::StartSpec> specs;
      std::set<std::string> labels;
      for (size_t i = 0; i < starts->size(); ++i) {
        ObjectReader r((*starts)[i], JoinPointer(pointer, i), problems);
        engine::StartSpec spec;
        auto type = r.Enum("type", true, {"given_path", "joint_line", "perturbed", "explicit"});
        if (type) spec.kind = StartKindOf(*type);
        if (type && *type == "perturbed") {
          if (auto of = r.Enum("of", false, {"given_path", "joint_line"})) spec.base = StartKindOf(*of);
          if (auto seed = r.Integer("seed", false, 0, 2147483647)) spec.seed = static_cast<std::uint64_t>(*seed);
          if (auto a = r.Number("amplitude_rad", false, Bound{0.0, true}, Bound{1.0})) spec.amplitude_rad = *a;
        }
        if (type && *type == "explicit") ReadSamples(r, &spec, problems);
        auto label = r.String("label", false, 100);
        r.Finish();
        if (!type) continue;
        spec.label = label ? *label
                           : (spec.kind == engine::StartKind::kPerturbed
                                  ? std::string("perturbed(") + engine::ToString(spec.base) +
                                        ", seed " + std::to_string(spec.seed) + ")"
                                  : std::string(engine::ToString(spec.kind)));
        if (!labels.insert(spec.label).second) {
          problems->Add(JoinPointer(pointer, i), "order",
                        "repeats the start '" + spec.label + "'; give it a distinct label or seed");
        }
        specs.push_back(spec);
      }
      job->optimal.starts = specs;
    }
  }
  s.Finish();
}

void ReadVerification(const Json& value, Job* job, Problems* problems) {
  ObjectReader v(value, "/verification", problems);
  engine::VerifyOptions& o = job->optimal.verify_options;
  if (auto enabled = v.Bool("enabled", false)) job->optimal.verify = *enabled;
  if (auto hold = v.Enum("hold", false, {"zoh", "linear"})) {
    o.hold = *hold == "zoh" ? engine::TorqueHold::kZeroOrder : engine::TorqueHold::kLinear;
  }
  if (auto method = v.Enum("method", false, {"bdf", "adams"})) {
    o.method = *method == "bdf" ? engine::IntegratorMethod::kBdf : engine::IntegratorMethod::kAdams;
  }
  if (auto r = v.Number("rtol", false, Bound{0.0, true}, Bound{1e-2})) o.rtol = *r;
  if (auto a = v.Number("atol", false, Bound{0.0, true}, Bound{1e-2})) o.atol = *a;
  if (auto c = v.Integer("checks_per_interval", false, 0, 1000)) o.checks_per_interval = *c;
  v.Finish();
}

void ReadRefine(const Json& value, const JobLimits& limits, Job* job, Problems* problems) {
  ObjectReader r(value, "/refine", problems);
  if (auto enabled = r.Bool("enabled", false)) job->optimal.refine = *enabled;
  if (auto shooting = r.Bool("shooting", false)) job->optimal.refine_shooting = *shooting;
  engine::IlpOptions& ilp = job->optimal.refine_ilp;
  if (auto t = r.Number("tolerance", false, Bound{0.0, true}, Bound{1.0})) {
    job->optimal.refine_tolerance = *t;
  }
  if (auto v = r.Number("rtol", false, Bound{0.0, true}, Bound{1e-2})) ilp.transition.rtol = *v;
  if (auto v = r.Number("atol", false, Bound{0.0, true}, Bound{1e-2})) ilp.transition.atol = *v;
  if (auto v = r.Integer("max_iterations", false, 1, 1000)) ilp.max_iterations = *v;
  if (auto v = r.Integer("interior_checks", false, 0, 20)) ilp.interior_checks = *v;
  // The torque between the set points of the refinement's continuous model: held over each
  // interval (as the Euler ILP assumes) or ramping linearly to the next interval's torque.
  if (auto hold = r.Enum("hold", false, {"zoh", "linear"})) ilp.transition.hold = *hold == "linear" ? engine::TorqueHold::kLinear : engine::TorqueHold::kZeroOrder;
  if (const Json* list = r.Get("mesh_study", false)) {
    const std::string at = r.PointerTo("mesh_study");
    if (!list->is_array()) {
      problems->Add(at, "type", "must be an array of numbers of set points, e.g. [20, 40, 80, 160]");
    } else if (list->empty() || list->size() > 8) {
      problems->Add(at, "size", "must hold 1 to 8 numbers of set points, got " + std::to_string(list->size()));
    } else {
      for (size_t i = 0; i < list->size(); ++i) {
        const std::string pointer = at + "/" + std::to_string(i);
        const Json& m = (*list)[i];
        if (!m.is_number_integer()) {
          problems->Add(pointer, "type", "must be an integer number of set points");
        } else if (m.get<int64_t>() < 2) {
          problems->Add(pointer, "out_of_range", "must be >= 2, got " + m.dump());
        } else if (m.get<int64_t>() > limits.max_set_points) {
          OverLimit(problems, pointer, limits.max_set_points, "set points are", "max_set_points",
                    m.dump());
        } else if (i > 0 && m.get<int64_t>() <= (*list)[i - 1].get<int64_t>()) {
          problems->Add(pointer, "out_of_range", "must be larger than the one before it");
        } else {
          job->optimal.mesh_study.push_back(m.get<int>());
        }
      }
    }
    if (!job->optimal.refine) {
      problems->Add(at, "exclusive", "a mesh study refines each mesh: it needs refine.enabled true");
    }
  }
  r.Finish();
}

void ReadConstraintModes(ObjectReader& c, Job* job) {
  if (auto v = c.Bool("static_bound", false)) job->optimal.static_bound = *v;
  if (auto v = c.Enum("zmp_mode", false, {"in_lp", "post_check"})) {
    job->optimal.ilp.zmp_mode = *v == "in_lp" ? engine::RowMode::kInLp : engine::RowMode::kPostCheck;
  }
  if (auto v = c.Enum("jerk_mode", false, {"in_lp", "post_check"})) {
    job->optimal.ilp.jerk_mode = *v == "in_lp" ? engine::RowMode::kInLp : engine::RowMode::kPostCheck;
  }
}

}  // namespace dlcc::jobs::internal
