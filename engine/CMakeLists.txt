# dlcc_engine: the numerics. No I/O, no HTTP, no database.

# A sanitizer build may leave the numerics uninstrumented (-DDLCC_SANITIZE_ENGINE=OFF, as
# deploy/sanitizers.sh does for the daemon's tests: an instrumented solve is 10-20x slower; the
# engine's own tests ran clean under ASan + UBSan, docs/RELIABILITY.md). The top level's
# -fsanitize compile options are dropped for this folder, except for the parallel starts
# (study/optimal_study.cc, the engine's only threads), which stay instrumented. Uninstrumented
# code is not checked, and gives no false reports either.
set(_dlcc_instrumented_options "")
if(NOT DLCC_SANITIZE_ENGINE AND (DLCC_SANITIZE OR DLCC_SANITIZE_THREAD))
  get_directory_property(_dlcc_instrumented_options COMPILE_OPTIONS)
  set_directory_properties(PROPERTIES COMPILE_OPTIONS "")
  set_source_files_properties(study/optimal_study.cc PROPERTIES COMPILE_OPTIONS "${_dlcc_instrumented_options}")
endif()

# Preset URDFs are compiled in, so the library needs no data files at run time.
dlcc_embed_text(${CMAKE_CURRENT_SOURCE_DIR}/model/presets/biped10.urdf dlcc::engine::internal
  kBiped10Urdf biped10_cc)

add_library(dlcc_engine
  model/model.cc
  model/joint_motion.cc
  model/planar_chain.cc
  model/urdf.cc
  model/presets.cc
  ${biped10_cc}
  dynamics/dynamics.cc
  dynamics/support_schedule.cc
  ik/inverse_kinematics.cc
  path/path.cc
  path/joint_trajectory.cc
  given_path/given_path.cc
  lp/lp.cc
  lp/clp_solver.cc
  lp/glpk_solver.cc
  problem/constraints.cc
  problem/rows.cc
  problem/series.cc
  ilp/ilp.cc
  ilp/defect.cc
  ilp/lp_assembly.cc
  ilp/coarse_basis.cc
  ilp/second_order.cc
  ilp/discrete_dynamics.cc
  ilp/starts.cc
  study/optimal_study.cc
  study/study_summary.cc
  nlp/ipopt_crosscheck.cc
  integrate/verify.cc
  integrate/transition.cc
  integrate/shooting.cc
  util/allocator.cc
)
target_include_directories(dlcc_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dlcc_engine
  PUBLIC Eigen3::Eigen
  PUBLIC Threads::Threads
  PRIVATE dlcc_warnings Ceres::ceres urdfdom::urdfdom_model PkgConfig::CLP PkgConfig::IPOPT dlcc_glpk
          SUNDIALS::cvodes SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense)

# The Jet arithmetic of dynamics.cc (ceres::Jet<double, 8>: a value and an 8-vector) is many
# tiny Eigen assignments; within GCC's default inlining limits they stayed out-of-line calls,
# 45% of the biped's ILP time (perf). Raised for this file only: the Jacobians 2.1x (arm2) to
# 2.3x (biped10) faster, the same results to the last bit (no FMA contraction without -march).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_property(SOURCE dynamics/dynamics.cc APPEND PROPERTY COMPILE_OPTIONS
    "--param=max-inline-insns-single=2000" "--param=inline-unit-growth=400" "--param=large-function-growth=1000")
endif()
