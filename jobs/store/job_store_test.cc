// The store contract (job_store.h), one suite run unchanged against every backend: SQLite in a
// temporary folder, and PostgreSQL in a fresh database per test when
// DLCC_TEST_POSTGRES_ADMIN_URL names a server (tests/services/postgres.sh starts one; .ci/run
// does). Without it the PostgreSQL cases are skipped, and say so (failed instead when
// DLCC_TEST_REQUIRE_SERVICES is set, as deploy/test.sh does).
#include <gtest/gtest.h>
#include <pqxx/pqxx>

#include <sqlite3.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <latch>
#include <random>
#include <set>
#include <thread>

#include "jobs/store/open_store.h"
#include "jobs/store/postgres_job_store.h"
#include "jobs/store/sqlite_job_store.h"
#include "tests/support/postgres_database.h"
#include "tests/support/required_service.h"

namespace dlcc::jobs {
namespace {

constexpr int64_t kT0 = 1'800'000'000'000;  // a fixed "now" (2027), so tests control time

// One empty store location per test; several stores may be opened on it (instances).
class Backend {
 public:
  explicit Backend(std::string kind) : kind_(std::move(kind)) {}
  ~Backend() {
    if (!folder_.empty()) std::filesystem::remove_all(folder_);
  }
  static const char* AdminUrl() { return testing_support::TemporaryPostgresDatabase::AdminUrl(); }
  bool available() const { return kind_ == "sqlite" || AdminUrl() != nullptr; }

  // The URL of this test's store, made on first use.
  std::string Url() {
    if (kind_ != "sqlite") return database_.Url();
    if (folder_.empty()) {
      static std::atomic<int> counter{0};
      folder_ = std::filesystem::temp_directory_path() /
                ("dlcc-store-test-" + std::to_string(getpid()) + "-" + std::to_string(++counter));
      std::filesystem::create_directories(folder_);
    }
    return "sqlite:" + (folder_ / "dlcc.sqlite3").string();
  }
  std::unique_ptr<JobStore> Open() {
    StoreSettings settings;
    settings.url = Url();
    return OpenJobStore(settings);
  }

 private:
  std::string kind_;
  testing_support::TemporaryPostgresDatabase database_;
  std::filesystem::path folder_;
};

NewJob MakeJob(const std::string& id, int priority = 0, int64_t created = kT0) {
  NewJob job;
  job.id = id;
  job.name = "name-" + id;
  job.priority = priority;
  job.max_attempts = 2;
  job.time_limit_s = 60;
  job.description = R"({"job":")" + id + R"("})";
  job.created_ms = created;
  return job;
}

const WorkerLease kA{"instance-a", 10'000};
const WorkerLease kB{"instance-b", 10'000};

class JobStoreContract : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    backend_ = std::make_unique<Backend>(GetParam());
    if (!backend_->available()) {
      DLCC_SKIP_OR_FAIL("DLCC_TEST_POSTGRES_ADMIN_URL is not set: no PostgreSQL server to test on "
                        "(tests/services/postgres.sh start DIR starts one)");
    }
    store_ = backend_->Open();
  }
  std::unique_ptr<Backend> backend_;
  std::unique_ptr<JobStore> store_;
};

TEST_P(JobStoreContract, StoresAJobAndReadsItBack) {
  NewJob job = MakeJob("j1", 3);
  job.idempotency_key = "key-1";
  const InsertOutcome inserted = store_->Insert(job, 100);
  ASSERT_EQ(inserted.kind, InsertOutcome::Kind::kCreated);
  EXPECT_GT(inserted.job.seq, 0);
  const std::optional<JobRecord> read = store_->Get("j1");
  ASSERT_TRUE(read);
  EXPECT_EQ(read->id, "j1");
  EXPECT_EQ(read->name, "name-j1");
  EXPECT_EQ(read->status, JobStatus::kQueued);
  EXPECT_EQ(read->priority, 3);
  EXPECT_EQ(read->max_attempts, 2);
  EXPECT_EQ(read->time_limit_s, 60);
  EXPECT_EQ(read->description, job.description);
  EXPECT_EQ(read->idempotency_key, "key-1");
  EXPECT_EQ(read->created_ms, kT0);
  EXPECT_FALSE(read->started_ms);
  EXPECT_FALSE(store_->Get("nope"));
  EXPECT_EQ(store_->schema_version() > 0, true);
  EXPECT_FALSE(store_->location().empty());
}

TEST_P(JobStoreContract, IdempotencyKeysReplayOrConflict) {
  NewJob job = MakeJob("j1");
  job.idempotency_key = "k";
  ASSERT_EQ(store_->Insert(job, 100).kind, InsertOutcome::Kind::kCreated);
  NewJob again = MakeJob("j2");
  again.idempotency_key = "k";
  again.description = job.description;
  const InsertOutcome replay = store_->Insert(again, 100);
  EXPECT_EQ(replay.kind, InsertOutcome::Kind::kExisting);
  EXPECT_EQ(replay.job.id, "j1");
  again.description = R"({"other":1})";
  const InsertOutcome conflict = store_->Insert(again, 100);
  EXPECT_EQ(conflict.kind, InsertOutcome::Kind::kConflict);
  EXPECT_EQ(conflict.job.id, "j1");
  EXPECT_FALSE(store_->Get("j2"));
}

TEST_P(JobStoreContract, AFullQueueStoresNothing) {
  ASSERT_EQ(store_->Insert(MakeJob("j1"), 2).kind, InsertOutcome::Kind::kCreated);
  ASSERT_EQ(store_->Insert(MakeJob("j2"), 2).kind, InsertOutcome::Kind::kCreated);
  EXPECT_EQ(store_->Insert(MakeJob("j3"), 2).kind, InsertOutcome::Kind::kQueueFull);
  EXPECT_FALSE(store_->Get("j3"));
  EXPECT_EQ(store_->CountByStatus()[JobStatus::kQueued], 2);
}

TEST_P(JobStoreContract, ListsNewestFirstWithFiltersAndPages) {
  for (int i = 0; i < 7; ++i) store_->Insert(MakeJob("j" + std::to_string(i), 0, kT0 + i), 100);
  JobFilter filter;
  filter.limit = 3;
  std::vector<std::string> seen;
  for (;;) {
    const JobPage page = store_->List(filter);
    for (const JobRecord& job : page.jobs) seen.push_back(job.id);
    if (!page.next_before_seq) break;
    filter.before_seq = page.next_before_seq;
  }
  EXPECT_EQ(seen, (std::vector<std::string>{"j6", "j5", "j4", "j3", "j2", "j1", "j0"}));
  JobFilter by_time;
  by_time.created_from_ms = kT0 + 2;
  by_time.created_to_ms = kT0 + 4;
  EXPECT_EQ(store_->List(by_time).jobs.size(), 2u);
  JobFilter by_name;
  by_name.name = "name-j3";
  ASSERT_EQ(store_->List(by_name).jobs.size(), 1u);
  JobFilter by_status;
  by_status.status = JobStatus::kRunning;
  EXPECT_TRUE(store_->List(by_status).jobs.empty());
}

TEST_P(JobStoreContract, ClaimsByPriorityThenAgeUnderALease) {
  store_->Insert(MakeJob("low", -5), 100);
  store_->Insert(MakeJob("old", 0), 100);
  store_->Insert(MakeJob("new", 0), 100);
  store_->Insert(MakeJob("high", 7), 100);
  std::vector<std::string> order;
  while (std::optional<JobRecord> job = store_->ClaimNext(kT0, kA)) {
    EXPECT_EQ(job->status, JobStatus::kRunning);
    EXPECT_EQ(job->attempts, 1);
    EXPECT_EQ(job->lease_owner, "instance-a");
    order.push_back(job->id);
  }
  EXPECT_EQ(order, (std::vector<std::string>{"high", "old", "new", "low"}));
  EXPECT_EQ(store_->Get("old")->started_ms, kT0);
}

TEST_P(JobStoreContract, SharesWorkFairlyBetweenSweeps) {
  NewSweep a{"sa", "A", "{}", "", "", kT0}, b{"sb", "B", "{}", "", "", kT0};
  std::vector<NewJob> ja, jb;
  for (int i = 0; i < 3; ++i) {
    ja.push_back(MakeJob("a" + std::to_string(i)));
    ja.back().sweep_index = i;
    jb.push_back(MakeJob("b" + std::to_string(i)));
    jb.back().sweep_index = i;
  }
  ASSERT_EQ(store_->InsertSweep(a, ja, 100).kind, InsertOutcome::Kind::kCreated);
  ASSERT_EQ(store_->InsertSweep(b, jb, 100).kind, InsertOutcome::Kind::kCreated);
  // Two claims at a time: one from each sweep, although all of A was submitted first.
  const auto first = store_->ClaimNext(kT0, kA);
  const auto second = store_->ClaimNext(kT0, kA);
  ASSERT_TRUE(first && second);
  EXPECT_NE(first->sweep_id, second->sweep_id);
  const std::optional<SweepRecord> sweep = store_->GetSweep("sa");
  ASSERT_TRUE(sweep);
  EXPECT_EQ(sweep->job_count, 3);
  EXPECT_EQ(sweep->counts.at(JobStatus::kRunning) + sweep->counts.at(JobStatus::kQueued), 3);
  const std::vector<JobRecord> jobs = store_->SweepJobs("sb");
  ASSERT_EQ(jobs.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(jobs[i].sweep_index, i);
}

TEST_P(JobStoreContract, OnlyTheLeaseHolderFinishesOrRequeues) {
  store_->Insert(MakeJob("j"), 100);
  ASSERT_TRUE(store_->ClaimNext(kT0, kA));
  EXPECT_FALSE(store_->Finish("j", "instance-b", JobStatus::kSucceeded, "", std::nullopt, kT0 + 1));
  EXPECT_FALSE(store_->Requeue("j", "instance-b", true, kT0 + 1));
  EXPECT_EQ(store_->Get("j")->status, JobStatus::kRunning);
  JobResultRef result{"results/j", R"({"dlcc_kg":1.5})", 1234};
  EXPECT_TRUE(store_->Finish("j", "instance-a", JobStatus::kSucceeded, "", result, kT0 + 2));
  const std::optional<JobRecord> done = store_->Get("j");
  EXPECT_EQ(done->status, JobStatus::kSucceeded);
  EXPECT_EQ(done->finished_ms, kT0 + 2);
  EXPECT_EQ(done->result_directory, "results/j");
  EXPECT_EQ(done->summary, R"({"dlcc_kg":1.5})");
  EXPECT_EQ(store_->ResultBytes(), 1234);
  EXPECT_FALSE(store_->Finish("j", "instance-a", JobStatus::kFailed, "{}", std::nullopt, kT0 + 3));
}

TEST_P(JobStoreContract, RequeueAtShutdownGivesTheAttemptBack) {
  store_->Insert(MakeJob("j"), 100);
  ASSERT_TRUE(store_->ClaimNext(kT0, kA));
  EXPECT_TRUE(store_->Requeue("j", "instance-a", /*count_attempt=*/false, kT0 + 1));
  EXPECT_EQ(store_->Get("j")->status, JobStatus::kQueued);
  EXPECT_EQ(store_->Get("j")->attempts, 0);
  ASSERT_TRUE(store_->ClaimNext(kT0 + 2, kB));
  EXPECT_EQ(store_->Get("j")->attempts, 1);
  EXPECT_EQ(store_->Get("j")->lease_owner, "instance-b");
}

TEST_P(JobStoreContract, CancelStopsQueuedAtOnceAndFlagsRunning) {
  store_->Insert(MakeJob("queued"), 100);
  store_->Insert(MakeJob("running", 5), 100);
  ASSERT_EQ(store_->ClaimNext(kT0, kA)->id, "running");
  EXPECT_EQ(store_->Cancel("queued", kT0 + 1), JobStatus::kCancelled);
  EXPECT_EQ(store_->Get("queued")->finished_ms, kT0 + 1);
  EXPECT_EQ(store_->Get("queued")->error, R"({"code":"cancelled","message":"cancelled while queued"})");
  EXPECT_EQ(store_->Cancel("running", kT0 + 1), JobStatus::kRunning);
  EXPECT_TRUE(store_->Get("running")->cancel_requested);
  EXPECT_FALSE(store_->Cancel("nope", kT0));
  // The holder learns of it at its next renewal (the cancel may have reached another instance).
  const LeaseRenewal renewal = store_->RenewLeases(kA, kT0 + 2);
  EXPECT_EQ(renewal.held, std::vector<std::string>{"running"});
  EXPECT_EQ(renewal.cancel_requested, std::vector<std::string>{"running"});
  EXPECT_TRUE(store_->RenewLeases(kB, kT0 + 2).held.empty());
}

TEST_P(JobStoreContract, ExpiredLeasesAreTakenBackAndRenewedOnesAreNot) {
  for (const char* id : {"kept", "lost", "last"}) store_->Insert(MakeJob(id), 100);
  ASSERT_EQ(store_->ClaimNext(kT0, kA)->id, "kept");
  ASSERT_EQ(store_->ClaimNext(kT0, kB)->id, "lost");
  // "last" has one attempt left after this claim, which also dies.
  ASSERT_EQ(store_->ClaimNext(kT0, kB)->id, "last");
  ASSERT_TRUE(store_->Requeue("last", "instance-b", /*count_attempt=*/true, kT0 + 1));
  ASSERT_EQ(store_->ClaimNext(kT0 + 1, kB)->attempts, 2);
  // A renews; B has died. Before B's lease runs out nothing is taken back.
  store_->RenewLeases(kA, kT0 + 9'000);
  EXPECT_TRUE(store_->RecoverInterrupted(kT0 + 9'000, RecoveryScope::kExpiredLeases).requeued.empty());
  const RecoveryReport report = store_->RecoverInterrupted(kT0 + 12'000, RecoveryScope::kExpiredLeases);
  EXPECT_EQ(report.requeued, std::vector<std::string>{"lost"});
  EXPECT_EQ(report.failed, std::vector<std::string>{"last"});
  EXPECT_EQ(store_->Get("kept")->status, JobStatus::kRunning);
  EXPECT_EQ(store_->Get("lost")->status, JobStatus::kQueued);
  EXPECT_EQ(store_->Get("last")->status, JobStatus::kFailed);
  // The same words from every backend (written once, job_store.h).
  EXPECT_EQ(store_->Get("last")->error,
            R"({"code":"interrupted","message":"the process running it stopped, 2 of 2 attempts"})");
  // B comes back from a long pause: its outcome for the job it lost is not recorded.
  EXPECT_FALSE(store_->Finish("lost", "instance-b", JobStatus::kSucceeded, "", std::nullopt, kT0 + 13'000));
  // Start-up of the only instance takes back everything, lease or not.
  EXPECT_EQ(store_->RecoverInterrupted(kT0 + 13'000, RecoveryScope::kEveryRunningJob).requeued,
            std::vector<std::string>{"kept"});
}

TEST_P(JobStoreContract, ConcurrentClaimersTakeEachJobExactlyOnce) {
  constexpr int kJobs = 120;
  for (int i = 0; i < kJobs; ++i) store_->Insert(MakeJob("j" + std::to_string(i)), 1000);
  // Two instances (two store objects on one database), two claiming threads each.
  std::unique_ptr<JobStore> other = backend_->Open();
  std::mutex mutex;
  std::multiset<std::string> claimed;
  auto claimer = [&](JobStore* store, const WorkerLease& lease) {
    while (std::optional<JobRecord> job = store->ClaimNext(kT0, lease)) {
      EXPECT_TRUE(store->Finish(job->id, lease.owner, JobStatus::kSucceeded, "", std::nullopt, kT0));
      const std::lock_guard<std::mutex> lock(mutex);
      claimed.insert(job->id);
    }
  };
  std::vector<std::thread> threads;
  threads.emplace_back(claimer, store_.get(), kA);
  threads.emplace_back(claimer, store_.get(), kA);
  threads.emplace_back(claimer, other.get(), kB);
  threads.emplace_back(claimer, other.get(), kB);
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(claimed.size(), static_cast<size_t>(kJobs));
  EXPECT_EQ(std::set<std::string>(claimed.begin(), claimed.end()).size(), static_cast<size_t>(kJobs));
  EXPECT_EQ(store_->CountByStatus()[JobStatus::kSucceeded], kJobs);
}

TEST_P(JobStoreContract, ASweepIsStoredWholeAndCancelledWhole) {
  NewSweep sweep{"s1", "sweep", R"({"s":1})", "sk", "", kT0};
  std::vector<NewJob> jobs;
  for (int i = 0; i < 4; ++i) {
    jobs.push_back(MakeJob("s1-" + std::to_string(i)));
    jobs.back().sweep_index = i;
    jobs.back().sweep_values = R"({"/x":)" + std::to_string(i) + "}";
  }
  EXPECT_EQ(store_->InsertSweep(sweep, jobs, 3).kind, InsertOutcome::Kind::kQueueFull);
  EXPECT_FALSE(store_->GetSweep("s1"));
  ASSERT_EQ(store_->InsertSweep(sweep, jobs, 100).kind, InsertOutcome::Kind::kCreated);
  EXPECT_EQ(store_->InsertSweep(sweep, jobs, 100).kind, InsertOutcome::Kind::kExisting);
  ASSERT_TRUE(store_->ClaimNext(kT0, kA));
  const auto running = store_->CancelSweep("s1", kT0 + 1);
  ASSERT_TRUE(running);
  EXPECT_EQ(running->size(), 1u);
  const SweepRecord after = *store_->GetSweep("s1");
  EXPECT_TRUE(after.cancel_requested);
  EXPECT_EQ(after.counts.at(JobStatus::kCancelled), 3);
  EXPECT_EQ(after.counts.at(JobStatus::kRunning), 1);
  EXPECT_FALSE(after.finished_ms);
  EXPECT_EQ(store_->SweepJobs("s1")[2].sweep_values, R"({"/x":2})");
  EXPECT_FALSE(store_->CancelSweep("nope", kT0));
  EXPECT_EQ(store_->ListSweeps({}).sweeps.size(), 1u);
}

TEST_P(JobStoreContract, RetentionFindsAndDeletesFinishedJobs) {
  store_->Insert(MakeJob("old"), 100);
  store_->Insert(MakeJob("new"), 100);
  store_->Cancel("old", kT0);
  store_->Cancel("new", kT0 + 10'000);
  const std::vector<JobRecord> expired = store_->FinishedBefore(kT0 + 5'000, 10);
  ASSERT_EQ(expired.size(), 1u);
  EXPECT_EQ(expired[0].id, "old");
  EXPECT_TRUE(store_->Delete("old"));
  EXPECT_FALSE(store_->Delete("old"));
  EXPECT_FALSE(store_->Get("old"));
}

TEST_P(JobStoreContract, SchedulesFireEachSlotOnceEvenFromTwoInstances) {
  ScheduleRecord schedule;
  schedule.id = "c1";
  schedule.name = "nightly";
  schedule.description = R"({"cron":"0 2 * * *"})";
  schedule.baseline_ms = kT0;
  schedule.idempotency_key = "ck";
  schedule.created_ms = kT0;
  ScheduleRecord stored;
  ASSERT_EQ(store_->InsertSchedule(schedule, &stored), InsertOutcome::Kind::kCreated);
  EXPECT_EQ(store_->InsertSchedule(schedule, &stored), InsertOutcome::Kind::kExisting);
  std::unique_ptr<JobStore> other = backend_->Open();
  auto fire = [&](JobStore* store, const std::string& job_id) {
    FireRequest request;
    request.run = {"c1", kT0 + 3'600'000, "cron", kT0 + 3'600'000, "started", "", "", job_id};
    request.jobs.push_back(MakeJob(job_id));
    request.jobs.back().schedule_id = "c1";
    return store->FireSchedule(request);
  };
  std::atomic<int> fired{0}, handled{0};
  std::thread t1([&] { (fire(store_.get(), "from-a") == FireOutcome::kFired ? fired : handled)++; });
  std::thread t2([&] { (fire(other.get(), "from-b") == FireOutcome::kFired ? fired : handled)++; });
  t1.join();
  t2.join();
  EXPECT_EQ(fired.load(), 1);
  EXPECT_EQ(handled.load(), 1);
  EXPECT_EQ(store_->CountByStatus()[JobStatus::kQueued], 1);
  EXPECT_EQ(store_->ScheduleRuns("c1", 10).size(), 1u);
  // The fired job says which schedule started it, and the list filters by it.
  const std::string fired_id = store_->ScheduleRuns("c1", 10)[0].job_id;
  EXPECT_EQ(store_->Get(fired_id)->schedule_id, "c1");
  ASSERT_EQ(store_->Insert(MakeJob("by-hand"), 100).kind, InsertOutcome::Kind::kCreated);
  EXPECT_EQ(store_->Get("by-hand")->schedule_id, "");
  JobFilter by_schedule;
  by_schedule.schedule_id = "c1";
  const JobPage page = store_->List(by_schedule);
  ASSERT_EQ(page.jobs.size(), 1u);
  EXPECT_EQ(page.jobs[0].id, fired_id);
  EXPECT_EQ(page.jobs[0].schedule_id, "c1");
  EXPECT_EQ(store_->GetSchedule("c1")->last_slot_ms, kT0 + 3'600'000);
  schedule.paused = true;
  schedule.updated_ms = kT0 + 1;
  EXPECT_TRUE(store_->UpdateSchedule(schedule, kT0 + 1));
  EXPECT_TRUE(store_->GetSchedule("c1")->paused);
  EXPECT_FALSE(store_->GetSchedule("c1")->last_slot_ms);
  EXPECT_EQ(store_->ListSchedules(std::nullopt, 10).size(), 1u);
  EXPECT_TRUE(store_->DeleteSchedule("c1"));
  EXPECT_FALSE(store_->GetSchedule("c1"));
}

TEST_P(JobStoreContract, InstancesStartingTogetherMigrateOnce) {
  // Four instances open one fresh, empty store location at the same moment: every one opens
  // (none trips over another's half-applied migration) at the same schema version, and on
  // SQLite each migration is recorded exactly once.
  Backend fresh(GetParam());
  const std::string url = fresh.Url();  // made before the threads race to open it
  std::latch go(4);
  std::atomic<int> opened{0};
  std::vector<int> versions(4, -1);
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&, i] {
      go.arrive_and_wait();
      try {
        versions[i] = fresh.Open()->schema_version();
        ++opened;
      } catch (const std::exception& e) {
        ADD_FAILURE() << "instance " << i << ": " << e.what();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(opened.load(), 4);
  for (int v : versions) EXPECT_EQ(v, store_->schema_version());
  if (GetParam() == "sqlite") {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(url.substr(std::string("sqlite:").size()).c_str(), &db), SQLITE_OK);
    sqlite3_stmt* count = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT COUNT(*), COUNT(DISTINCT version), MAX(version) FROM schema_migrations",
                                 -1, &count, nullptr), SQLITE_OK);
    ASSERT_EQ(sqlite3_step(count), SQLITE_ROW);
    EXPECT_EQ(sqlite3_column_int(count, 0), sqlite3_column_int(count, 1)) << "a migration recorded twice";
    EXPECT_EQ(sqlite3_column_int(count, 2), store_->schema_version());
    sqlite3_finalize(count);
    sqlite3_close(db);
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, JobStoreContract, ::testing::Values("sqlite", "postgresql"),
                         [](const ::testing::TestParamInfo<std::string>& info) { return info.param; });

}  // namespace
namespace internal {
extern const char* const kSqliteMigration0001;
extern const char* const kSqliteMigration0002;
extern const char* const kSqliteMigration0003;
extern const char* const kSqliteMigration0004;
}  // namespace internal
namespace {

// A store made by a version before jobs knew their schedule: opening it migrates, and the jobs a
// schedule had started (directly, or through the sweep it fired) get that schedule's id.
TEST(SqliteStore, AnOldStoreLearnsWhichScheduleStartedEachJob) {
  Backend backend("sqlite");
  const std::string path = backend.Url().substr(std::string("sqlite:").size());
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  auto exec = [&](const std::string& sql) {
    char* error = nullptr;
    EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error), SQLITE_OK) << (error ? error : "");
    sqlite3_free(error);
  };
  exec("CREATE TABLE schema_migrations (version INTEGER PRIMARY KEY, applied_ms INTEGER NOT NULL)");
  const char* old[] = {internal::kSqliteMigration0001, internal::kSqliteMigration0002,
                       internal::kSqliteMigration0003, internal::kSqliteMigration0004};
  for (int v = 1; v <= 4; ++v) {
    exec(old[v - 1]);
    exec("INSERT INTO schema_migrations VALUES (" + std::to_string(v) + ", 0)");
  }
  const std::string job_columns = "(id, name, sweep_id, status, priority, max_attempts, time_limit_s, description, created_ms)";
  exec("INSERT INTO schedules (id, name, description, baseline_ms, created_ms, updated_ms) VALUES ('c1', 'n', '{}', 0, 0, 0)");
  exec("INSERT INTO sweeps (id, description, job_count, schedule_id, created_ms) VALUES ('s1', '{}', 1, 'c1', 0)");
  exec("INSERT INTO jobs " + job_columns + " VALUES ('direct', 'a', NULL, 'queued', 0, 3, 60, '{}', 1)");
  exec("INSERT INTO jobs " + job_columns + " VALUES ('swept', 'b', 's1', 'queued', 0, 3, 60, '{}', 2)");
  exec("INSERT INTO jobs " + job_columns + " VALUES ('by-hand', 'c', NULL, 'queued', 0, 3, 60, '{}', 3)");
  exec("INSERT INTO schedule_runs (schedule_id, slot_ms, trigger, fired_ms, outcome, job_id) VALUES ('c1', 5, 'manual', 5, 'started', 'direct')");
  sqlite3_close(db);

  std::unique_ptr<JobStore> store = backend.Open();
  EXPECT_EQ(store->schema_version(), 5);
  EXPECT_EQ(store->Get("direct")->schedule_id, "c1");
  EXPECT_EQ(store->Get("swept")->schedule_id, "c1");
  EXPECT_EQ(store->Get("by-hand")->schedule_id, "");
}

TEST(PostgresStore, AFreshDatabaseMigratesConcurrently) {
  if (Backend::AdminUrl() == nullptr) DLCC_SKIP_OR_FAIL("DLCC_TEST_POSTGRES_ADMIN_URL is not set");
  Backend backend("postgresql");
  const std::string url = backend.Url();
  std::vector<std::thread> threads;
  std::atomic<int> ok{0};
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&] {
      try {
        PostgresStoreOptions options;
        options.url = url;
        if (PostgresJobStore(options).schema_version() == 2) ++ok;
      } catch (const StoreError& e) {
        ADD_FAILURE() << e.what();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(ok.load(), 4);
  pqxx::connection connection(url);
  pqxx::work tx(connection);
  EXPECT_EQ(tx.exec1("SELECT COUNT(*) FROM schema_migrations")[0].as<int>(), 2);
}

TEST(PostgresStore, AnUnreachableServerIsAStoreErrorNamingIt) {
  PostgresStoreOptions options;
  options.url = "postgresql://nobody:secret@127.0.0.1:1/none?connect_timeout=2";
  try {
    PostgresJobStore store(options);
    FAIL() << "connected to nothing";
  } catch (const StoreError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("cannot connect to PostgreSQL"), std::string::npos) << message;
    EXPECT_EQ(message.find("secret"), std::string::npos) << "the password leaked: " << message;
  }
}

TEST(StoreUrl, NamesWhatItCannotOpen) {
  EXPECT_FALSE(CheckStoreUrl(""));
  EXPECT_FALSE(CheckStoreUrl("sqlite:/tmp/x.sqlite3"));
  EXPECT_FALSE(CheckStoreUrl("postgresql://u@h/db"));
  EXPECT_TRUE(CheckStoreUrl("sqlite:"));
  EXPECT_TRUE(CheckStoreUrl("mysql://u@h/db"));
  EXPECT_EQ(RedactStoreUrl("postgresql://u:pw@h:5432/db"), "postgresql://u:***@h:5432/db");
  EXPECT_EQ(RedactStoreUrl("postgresql://u@h/db"), "postgresql://u@h/db");
}

}  // namespace
}  // namespace dlcc::jobs
