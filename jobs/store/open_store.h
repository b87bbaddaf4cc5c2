// Opens the job store a URL names: the embedded SQLite file, or a PostgreSQL database that
// several instances share.
//   ""                               SQLite at <data_dir>/dlcc.sqlite3
//   "sqlite:PATH"                    SQLite at PATH
//   "postgresql://..." / "postgres://..."  PostgreSQL (libpq connection URI)
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "jobs/store/job_store.h"

namespace dlcc::jobs {

struct StoreSettings {
  std::string url;
  std::filesystem::path data_dir;
  bool synchronous_full = false;  // SQLite only
};

// Why `url` names no store this program can open, or none when it does.
std::optional<std::string> CheckStoreUrl(const std::string& url);
// A URL fit for logs: any password replaced by "***".
std::string RedactStoreUrl(const std::string& url);
// Opens and migrates. Throws StoreError.
std::unique_ptr<JobStore> OpenJobStore(const StoreSettings& settings);

}  // namespace dlcc::jobs
