# dlcc_jobs: job descriptions (decoding, validation), result documents, running a job, and the
# durable queue: the stores (SQLite, PostgreSQL), the worker pool, the job service, archives.
dlcc_embed_text(${CMAKE_CURRENT_SOURCE_DIR}/store/migrations/sqlite/0001_initial.sql
  dlcc::jobs::internal kSqliteMigration0001 migration_0001_cc)
dlcc_embed_text(${CMAKE_CURRENT_SOURCE_DIR}/store/migrations/sqlite/0002_sweeps.sql
  dlcc::jobs::internal kSqliteMigration0002 migration_0002_cc)
dlcc_embed_text(${CMAKE_CURRENT_SOURCE_DIR}/store/migrations/sqlite/0003_schedules.sql
  dlcc::jobs::internal kSqliteMigration0003 migration_0003_cc)
dlcc_embed_text(${CMAKE_CURRENT_SOURCE_DIR}/store/migrations/sqlite/0004_leases.sql
  dlcc::jobs::internal kSqliteMigration0004 migration_0004_cc)
dlcc_embed_text(${CMAKE_CURRENT_SOURCE_DIR}/store/migrations/sqlite/0005_job_schedules.sql
  dlcc::jobs::internal kSqliteMigration0005 migration_0005_cc)
dlcc_embed_text(${CMAKE_CURRENT_SOURCE_DIR}/store/migrations/postgresql/0001_initial.sql
  dlcc::jobs::internal kPostgresMigration0001 pg_migration_0001_cc)
dlcc_embed_text(${CMAKE_CURRENT_SOURCE_DIR}/store/migrations/postgresql/0002_job_schedules.sql
  dlcc::jobs::internal kPostgresMigration0002 pg_migration_0002_cc)

# The offline report template, built from clients/dashboard at configure time (top level).
dlcc_embed_text(${DLCC_DASHBOARD_DIST}/report.html.in
  dlcc::jobs::internal kReportTemplate report_template_cc)

add_library(dlcc_jobs
  json_reader.cc
  job_decoder.cc
  tool_decoder.cc
  solver_decoder.cc
  result_json.cc
  job_runner.cc
  store/job_store.cc
  store/sqlite_job_store.cc
  ${migration_0001_cc}
  ${migration_0002_cc}
  ${migration_0003_cc}
  ${migration_0004_cc}
  ${migration_0005_cc}
  store/postgres_job_store.cc
  store/open_store.cc
  executor/command.cc
  executor/start_file.cc
  executor/worker.cc
  executor/crosscheck_process.cc
  executor/slurm_executor.cc
  ${pg_migration_0001_cc}
  ${pg_migration_0002_cc}
  ${report_template_cc}
  store/sqlite_schedules.cc
  schedule/schedule_spec.cc
  scheduler.cc
  time_text.cc
  sweep.cc
  sweep_report.cc
  schedule/time_zone.cc
  schedule/cron.cc
  worker_pool.cc
  job_service.cc
  job_service_sweeps.cc
  live_progress.cc
  artifacts.cc
  archive.cc
)
target_include_directories(dlcc_jobs PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dlcc_jobs
  PUBLIC dlcc_engine nlohmann_json::nlohmann_json
  PRIVATE dlcc_warnings SQLite::SQLite3 PkgConfig::PQXX LibArchive::LibArchive Threads::Threads)
