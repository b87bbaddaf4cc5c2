// Result archives: a job's inputs, result and series as one tar.gz (pax format, gzip), every
// member under one top folder named after the job, plus a README.txt that says what each file
// is. Built with libarchive. Thread-safe.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "jobs/job_runner.h"

namespace dlcc::jobs {

// What each file of a job's result is, for README.txt; "" for a name it does not know.
std::string DescribeResultFile(const std::string& name);
// README.txt of a job archive listing `files` (names as in the archive).
std::string JobArchiveReadme(const std::string& job_id, const std::vector<std::string>& files);

// report.html of a job archive: the offline report (clients/dashboard, compiled in) with the
// job's data inlined, so it opens from disk with no network and shows the dashboard's plots.
// `data_json`: {"id", "job": job.json, "result": result.json, "optimal_history_csv": text}
// (a bare result.json works too, with fewer figures).
std::string JobReportHtml(const std::string& data_json);

// Writes `members` as <root>/<name> into a tar.gz at `path` (atomically: temporary file and
// rename). Member names must be plain relative names without "..": checked, an invalid one is
// our bug. `mtime_s`: modification time of every member (seconds since the epoch).
// Throws ArtifactError (artifacts.h) when the file cannot be written.
void WriteTarGz(const std::filesystem::path& path, const std::string& root,
                const std::vector<JobFile>& members, int64_t mtime_s);

}  // namespace dlcc::jobs
