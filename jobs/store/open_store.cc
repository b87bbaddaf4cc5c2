#include "jobs/store/open_store.h"

#include "jobs/store/postgres_job_store.h"
#include "jobs/store/sqlite_job_store.h"

namespace dlcc::jobs {
namespace {

bool IsPostgresUrl(const std::string& url) {
  return url.starts_with("postgresql://") || url.starts_with("postgres://");
}

}  // namespace

std::optional<std::string> CheckStoreUrl(const std::string& url) {
  if (url.empty() || IsPostgresUrl(url)) return std::nullopt;
  if (url.starts_with("sqlite:")) {
    if (url.size() == 7) return "sqlite: needs a path (sqlite:/var/lib/dlcc/dlcc.sqlite3)";
    return std::nullopt;
  }
  return "store \"" + RedactStoreUrl(url) +
         "\" is not a store URL (sqlite:PATH, postgresql://USER@HOST:PORT/DATABASE, or empty for "
         "SQLite in the data dir)";
}

std::string RedactStoreUrl(const std::string& url) {
  // scheme://user:password@host -> scheme://user:***@host
  const size_t scheme = url.find("://");
  if (scheme == std::string::npos) return url;
  const size_t at = url.find('@', scheme + 3);
  const size_t colon = url.find(':', scheme + 3);
  if (at == std::string::npos || colon == std::string::npos || colon > at) return url;
  std::string redacted = url.substr(0, colon + 1);
  redacted += "***";
  redacted += url.substr(at);
  return redacted;
}

std::unique_ptr<JobStore> OpenJobStore(const StoreSettings& settings) {
  if (std::optional<std::string> problem = CheckStoreUrl(settings.url)) throw StoreError(*problem);
  if (IsPostgresUrl(settings.url)) {
    PostgresStoreOptions options;
    options.url = settings.url;
    return std::make_unique<PostgresJobStore>(options);
  }
  SqliteStoreOptions options;
  options.path = settings.url.starts_with("sqlite:")
                     ? settings.url.substr(7)
                     : (settings.data_dir / "dlcc.sqlite3").string();
  options.synchronous_full = settings.synchronous_full;
  return std::make_unique<SqliteJobStore>(options);
}

}  // namespace dlcc::jobs
