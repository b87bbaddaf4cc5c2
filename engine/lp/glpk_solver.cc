// GLPK behind LpSolver: one glp_prob per solve. GLPK keeps a thread-local environment; a thread
// that used it should call ReleaseLpThreadResources() before it exits (glp_free_env).
#include <algorithm>
#include <cmath>
#include <limits>

#include <glpk.h>

#include "engine/lp/lp.h"

namespace dlcc::engine {
namespace {

// GLPK bound type for [lower, upper] with infinite ends.
int BoundType(double lower, double upper) {
  const bool has_lower = std::isfinite(lower), has_upper = std::isfinite(upper);
  if (has_lower && has_upper) return lower == upper ? GLP_FX : GLP_DB;
  if (has_lower) return GLP_LO;
  if (has_upper) return GLP_UP;
  return GLP_FR;
}

double Finite(double value) { return std::isfinite(value) ? value : 0.0; }

class GlpkSolver : public LpSolver {
 public:
  bool UsesStartingBasis() const override { return false; }

  LpSolution Solve(const LinearProgram& lp, const LpBasis* /*start: not used*/) override {
    glp_prob* problem = glp_create_prob();
    glp_set_obj_dir(problem, lp.maximize ? GLP_MAX : GLP_MIN);
    const int rows = lp.num_rows(), cols = lp.num_cols();
    if (rows > 0) glp_add_rows(problem, rows);
    if (cols > 0) glp_add_cols(problem, cols);
    for (int i = 0; i < rows; ++i) {
      glp_set_row_bnds(problem, i + 1, BoundType(lp.row_lower[i], lp.row_upper[i]),
                       Finite(lp.row_lower[i]), Finite(lp.row_upper[i]));
    }
    for (int j = 0; j < cols; ++j) {
      glp_set_col_bnds(problem, j + 1, BoundType(lp.col_lower[j], lp.col_upper[j]),
                       Finite(lp.col_lower[j]), Finite(lp.col_upper[j]));
      glp_set_obj_coef(problem, j + 1, lp.objective[j]);
    }
    // 1-based arrays; GLPK rejects duplicate entries, so sum them first.
    std::vector<LinearProgram::Entry> entries = lp.entries;
    std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
      return a.row != b.row ? a.row < b.row : a.col < b.col;
    });
    std::vector<int> ia(1, 0), ja(1, 0);
    std::vector<double> ar(1, 0.0);
    for (const auto& e : entries) {
      if (ia.size() > 1 && ia.back() == e.row + 1 && ja.back() == e.col + 1) {
        ar.back() += e.value;
      } else {
        ia.push_back(e.row + 1);
        ja.push_back(e.col + 1);
        ar.push_back(e.value);
      }
    }
    glp_load_matrix(problem, static_cast<int>(ia.size()) - 1, ia.data(), ja.data(), ar.data());
    glp_smcp parameters;
    glp_init_smcp(&parameters);
    parameters.msg_lev = GLP_MSG_OFF;
    parameters.presolve = GLP_ON;
    parameters.meth = GLP_DUALP;
    parameters.tol_bnd = 1e-10;
    parameters.tol_dj = 1e-10;
    parameters.it_lim = PivotLimit(lp);
    glp_term_out(GLP_OFF);
    glp_scale_prob(problem, GLP_SF_AUTO);
    const int code = glp_simplex(problem, &parameters);
    LpSolution solution;
    const int status = glp_get_status(problem);
    if (code == 0 && status == GLP_OPT) {
      solution.status = LpStatus::kOptimal;
      solution.x.resize(cols);
      for (int j = 0; j < cols; ++j) solution.x[j] = glp_get_col_prim(problem, j + 1);
      solution.objective = glp_get_obj_val(problem);
      solution.reduced_costs.resize(cols);
      for (int j = 0; j < cols; ++j) solution.reduced_costs[j] = glp_get_col_dual(problem, j + 1);
      solution.row_duals.resize(glp_get_num_rows(problem));
      for (size_t i = 0; i < solution.row_duals.size(); ++i) {
        solution.row_duals[i] = glp_get_row_dual(problem, static_cast<int>(i) + 1);
      }
      NormalizeDuals(lp, &solution);
    } else if (code == GLP_ENOPFS || status == GLP_NOFEAS || status == GLP_INFEAS) {
      solution.status = LpStatus::kInfeasible;
    } else if (code == GLP_ENODFS || status == GLP_UNBND) {
      solution.status = LpStatus::kUnbounded;
    } else if (code == GLP_EITLIM || code == GLP_ETMLIM) {
      solution.status = LpStatus::kIterationLimit;
    } else {
      solution.status = LpStatus::kNumericalFailure;
    }
    solution.iterations = glp_get_it_cnt(problem);
    if (solution.status != LpStatus::kOptimal) {
      solution.message = std::string("GLPK's glp_simplex ended ") + ToString(solution.status) + " (return code " +
                         std::to_string(code) + ", status " + std::to_string(status) + ") after " +
                         std::to_string(solution.iterations) + " pivots.";
    }
    glp_delete_prob(problem);
    return solution;
  }
};

}  // namespace

std::unique_ptr<LpSolver> MakeGlpkSolver() { return std::make_unique<GlpkSolver>(); }

void ReleaseLpThreadResources() { glp_free_env(); }

}  // namespace dlcc::engine
