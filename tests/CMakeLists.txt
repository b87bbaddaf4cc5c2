# Cross-module tests and benchmarks; unit tests live beside the code and are registered here so
# that every test binary is declared in one place.
if(DLCC_BUILD_TESTS)
  set(DLCC_EXAMPLES_DIR ${PROJECT_SOURCE_DIR}/schemas/examples)

  add_executable(engine_tests ${PROJECT_SOURCE_DIR}/engine/dynamics/dynamics_test.cc
                              ${PROJECT_SOURCE_DIR}/engine/dynamics/driven_joints_test.cc
                              ${PROJECT_SOURCE_DIR}/engine/dynamics/support_schedule_test.cc
                              ${PROJECT_SOURCE_DIR}/engine/path/path_test.cc
                              ${PROJECT_SOURCE_DIR}/engine/lp/lp_test.cc
                              ${PROJECT_SOURCE_DIR}/engine/ilp/ilp_test.cc
                              ${PROJECT_SOURCE_DIR}/engine/ilp/second_order_test.cc
                              ${PROJECT_SOURCE_DIR}/engine/problem/rows_test.cc
                              ${PROJECT_SOURCE_DIR}/engine/util/option_checks_test.cc
                              ${PROJECT_SOURCE_DIR}/engine/util/outcome_test.cc)
  target_link_libraries(engine_tests PRIVATE dlcc_engine GTest::gtest_main
    SUNDIALS::cvodes SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense)
  target_compile_definitions(engine_tests PRIVATE
    DLCC_ARM6_URDF="${PROJECT_SOURCE_DIR}/tests/models/arm6.urdf"
    DLCC_UR5_URDF="${PROJECT_SOURCE_DIR}/tests/models/real/ur5_robot.urdf"
    DLCC_PANDA_URDF="${PROJECT_SOURCE_DIR}/tests/models/real/panda.urdf")
  gtest_discover_tests(engine_tests PROPERTIES LABELS "unit;property")

  add_executable(jobs_tests ${PROJECT_SOURCE_DIR}/jobs/job_decoder_test.cc
                            ${PROJECT_SOURCE_DIR}/jobs/schedule/cron_test.cc
                            ${PROJECT_SOURCE_DIR}/jobs/sweep_test.cc
                            ${PROJECT_SOURCE_DIR}/jobs/executor/crosscheck_process_test.cc)
  target_link_libraries(jobs_tests PRIVATE dlcc_jobs GTest::gtest_main Threads::Threads)
  # The cross-check child is the real daemon (jobs/executor/crosscheck_process.h).
  target_compile_definitions(jobs_tests PRIVATE DLCC_EXAMPLES_DIR="${DLCC_EXAMPLES_DIR}"
    DLCCD_PATH="$<TARGET_FILE:dlccd>")
  add_dependencies(jobs_tests dlccd)
  gtest_discover_tests(jobs_tests PROPERTIES LABELS "unit")

  # The store contract against SQLite and, when DLCC_TEST_POSTGRES_ADMIN_URL is set, PostgreSQL.
  add_executable(store_tests ${PROJECT_SOURCE_DIR}/jobs/store/job_store_test.cc)
  target_link_libraries(store_tests PRIVATE dlcc_jobs PkgConfig::PQXX GTest::gtest_main Threads::Threads)
  # The store contract on SQLite is a unit test; on PostgreSQL (and the PostgreSQL-only tests)
  # it needs a server and carries the postgresql label.
  gtest_discover_tests(store_tests TEST_FILTER "-PostgresStore.*:*/postgresql"
                       PROPERTIES LABELS "unit")
  gtest_discover_tests(store_tests TEST_FILTER "PostgresStore.*:*/postgresql"
                       PROPERTIES LABELS "postgresql")

  add_executable(given_path_tests given_path_bisection_test.cc)
  target_link_libraries(given_path_tests PRIVATE dlcc_jobs GTest::gtest_main)
  target_compile_definitions(given_path_tests PRIVATE DLCC_EXAMPLES_DIR="${DLCC_EXAMPLES_DIR}")
  gtest_discover_tests(given_path_tests PROPERTIES LABELS "golden" DISCOVERY_TIMEOUT 60)

  # The headline numbers against hand computations and a single-shooting reference of their own.
  add_executable(reference_tests independent_reference_test.cc pose_reference_test.cc)
  target_link_libraries(reference_tests PRIVATE dlcc_jobs PkgConfig::IPOPT urdfdom::urdfdom_model
    GTest::gtest_main)
  target_compile_definitions(reference_tests PRIVATE DLCC_EXAMPLES_DIR="${DLCC_EXAMPLES_DIR}")
  gtest_discover_tests(reference_tests PROPERTIES LABELS "golden" DISCOVERY_TIMEOUT 60)

  add_executable(optimal_tests optimal_study_test.cc verify_examples_test.cc)
  target_link_libraries(optimal_tests PRIVATE dlcc_jobs GTest::gtest_main)
  target_compile_definitions(optimal_tests PRIVATE DLCC_EXAMPLES_DIR="${DLCC_EXAMPLES_DIR}")
  gtest_discover_tests(optimal_tests PROPERTIES LABELS "golden" DISCOVERY_TIMEOUT 60)

  # The robustness corpus of the ILP: statuses and agreement over robots, constraints, meshes,
  # durations and both LP backends (tests/corpus).
  add_executable(corpus_tests corpus/robustness_test.cc)
  target_link_libraries(corpus_tests PRIVATE dlcc_jobs GTest::gtest_main)
  target_compile_definitions(corpus_tests PRIVATE DLCC_EXAMPLES_DIR="${DLCC_EXAMPLES_DIR}")
  gtest_discover_tests(corpus_tests PROPERTIES LABELS "property" TIMEOUT 1200 DISCOVERY_TIMEOUT 60)

  add_executable(nlp_tests ipopt_examples_test.cc)
  target_link_libraries(nlp_tests PRIVATE dlcc_jobs GTest::gtest_main)
  target_compile_definitions(nlp_tests PRIVATE DLCC_EXAMPLES_DIR="${DLCC_EXAMPLES_DIR}")
  gtest_discover_tests(nlp_tests PROPERTIES LABELS "golden" DISCOVERY_TIMEOUT 60)

  add_executable(integrate_tests ${PROJECT_SOURCE_DIR}/engine/integrate/verify_test.cc
                                 ${PROJECT_SOURCE_DIR}/engine/integrate/transition_test.cc
                                 ${PROJECT_SOURCE_DIR}/engine/integrate/shooting_test.cc)
  # Engine tests need the engine alone; tests on the shipped examples (which jobs/ decodes) are
  # the cross-module ones above.
  target_link_libraries(integrate_tests PRIVATE dlcc_engine GTest::gtest_main)
  gtest_discover_tests(integrate_tests PROPERTIES LABELS "property" DISCOVERY_TIMEOUT 60)

  # dlccd over real HTTP: each test starts the real daemon on port 0 with a temporary data dir.
  # The same suite twice: on SQLite, and (prefix "postgresql.", label postgresql) on a fresh
  # PostgreSQL database per daemon, which needs DLCC_TEST_POSTGRES_ADMIN_URL (deploy/test.sh
  # starts a server; `ctest -LE postgresql` leaves these out).
  add_executable(daemon_tests server/daemon_jobs_test.cc server/daemon_input_test.cc
                              server/daemon_sweeps_test.cc server/daemon_schedules_test.cc
                              server/daemon_shared_queue_test.cc server/daemon_slurm_test.cc
                              server/daemon_operations_test.cc)
  target_link_libraries(daemon_tests PRIVATE dlcc_server PkgConfig::PQXX GTest::gtest_main Threads::Threads)
  target_compile_definitions(daemon_tests PRIVATE DLCC_EXAMPLES_DIR="${DLCC_EXAMPLES_DIR}"
    DLCCD_PATH="$<TARGET_FILE:dlccd>" DLCC_CLI_PATH="$<TARGET_FILE:dlcc>"
    DLCC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(daemon_tests dlccd dlcc)
  # Each variant registers only the tests that apply to it, so that none is "skipped" by
  # design: SharedQueue needs a shared PostgreSQL store; SlurmExecutor chooses Slurm itself and
  # runs in the local-executor variants; DaemonSqliteOperations works on the SQLite file (backup,
  # schema versions); DaemonOperations (kill -9 attempts, SIGTERM) is about the local executor.
  gtest_discover_tests(daemon_tests TEST_FILTER "-SharedQueue.*"
                       PROPERTIES LABELS "integration" TIMEOUT 600)
  # (One label each: gtest_discover_tests flattens a "a;b" value into the property list.)
  gtest_discover_tests(daemon_tests TEST_PREFIX "postgresql." TEST_FILTER "-DaemonSqliteOperations.*"
                       PROPERTIES ENVIRONMENT "DLCC_TEST_STORE=postgresql" LABELS "postgresql"
                       TIMEOUT 600)
  # And a third time with the Slurm executor (needs SLURM_CONF: tests/services/slurm.sh).
  gtest_discover_tests(daemon_tests TEST_PREFIX "slurm." TEST_FILTER "-SharedQueue.*:SlurmExecutor.*:DaemonOperations.*:DaemonSqliteOperations.*"
                       PROPERTIES ENVIRONMENT "DLCC_TEST_EXECUTOR=slurm" LABELS "slurm"
                       TIMEOUT 600)

  # Node (the top-level CMakeLists requires it) and Python 3 are required: a test suite that
  # quietly left out its Node and Python tests would still report 100% passed.
  find_package(Python3 COMPONENTS Interpreter REQUIRED)

  # The JSON Schema side of the contract: ajv on the same examples, and on real results.
  add_test(NAME schema_examples_ajv
           COMMAND ${NODE} ${PROJECT_SOURCE_DIR}/tests/schema/validate_examples.mjs)
  set_tests_properties(schema_examples_ajv PROPERTIES LABELS "unit")
  add_test(NAME cli_solve_end_to_end
           COMMAND ${PROJECT_SOURCE_DIR}/tests/cli/solve_test.sh $<TARGET_FILE:dlcc> ${NODE}
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_solve_end_to_end PROPERTIES LABELS "integration")
  add_test(NAME cli_remote_end_to_end
           COMMAND ${PROJECT_SOURCE_DIR}/tests/cli/remote_test.sh $<TARGET_FILE:dlcc> $<TARGET_FILE:dlccd>
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_remote_end_to_end PROPERTIES LABELS "integration" TIMEOUT 300)
  # The dashboard in Chromium against a real dlccd, from the pages this build compiled in.
  add_test(NAME dashboard_browser
           COMMAND ${NODE} ${PROJECT_SOURCE_DIR}/clients/dashboard/test/dashboard.test.mjs $<TARGET_FILE:dlccd>)
  set_tests_properties(dashboard_browser PROPERTIES LABELS "browser;integration" TIMEOUT 300
                       ENVIRONMENT "DLCC_DASHBOARD_DIST=${DLCC_DASHBOARD_DIST}")
  # schemas/openapi.yaml against the live routes of a real dlccd (every operation exercised).
  add_test(NAME openapi_live_routes
           COMMAND ${NODE} ${PROJECT_SOURCE_DIR}/tests/schema/check_openapi.mjs $<TARGET_FILE:dlccd>)
  set_tests_properties(openapi_live_routes PROPERTIES LABELS "integration" TIMEOUT 300)
  # The Python client (standard library only) against real daemons.
  add_test(NAME python_client
           COMMAND ${Python3_EXECUTABLE} -m unittest discover -s ${PROJECT_SOURCE_DIR}/clients/python/tests)
  set_tests_properties(python_client PROPERTIES LABELS "integration" TIMEOUT 300
                       ENVIRONMENT "DLCCD=$<TARGET_FILE:dlccd>")
  # Every fenced block of the Markdown the repository ships is run against a real dlccd, or
  # compared with the file it shows, or names the test that runs it (tests/docs).
  add_test(NAME docs_examples
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/docs/docs_examples_test.py
                   --dlccd $<TARGET_FILE:dlccd> --cli $<TARGET_FILE:dlcc>)
  set_tests_properties(docs_examples PROPERTIES LABELS "integration" TIMEOUT 600)
  # Fault injection, load and security checks against real daemons (tests/reliability).
  add_subdirectory(reliability)
endif()

if(DLCC_BUILD_BENCHMARKS)
  add_executable(engine_bench bench/engine_bench.cc bench/bench_main.cc)
  target_link_libraries(engine_bench PRIVATE dlcc_jobs benchmark::benchmark)
  target_compile_definitions(engine_bench PRIVATE DLCC_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/schemas/examples")
  # The robustness corpus as a table (docs/PERFORMANCE.md): build/tests/robustness_corpus [STRIDE].
  add_executable(robustness_corpus bench/robustness_corpus.cc)
  target_link_libraries(robustness_corpus PRIVATE dlcc_jobs)
  target_compile_definitions(robustness_corpus PRIVATE DLCC_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/schemas/examples")
  add_executable(ilp_bench bench/ilp_bench.cc bench/bench_main.cc)
  target_link_libraries(ilp_bench PRIVATE dlcc_jobs benchmark::benchmark)
  target_compile_definitions(ilp_bench PRIVATE DLCC_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/schemas/examples")
endif()
