#include "jobs/artifacts.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>

namespace dlcc::jobs {
namespace {

constexpr const char* kResults = "results";
constexpr const char* kIncomingPrefix = ".incoming-";

[[noreturn]] void Fail(const std::string& what, const std::filesystem::path& path, int error) {
  throw ArtifactError(what + " " + path.string() + ": " + std::strerror(error));
}

void WriteAndSync(const std::filesystem::path& path, const std::string& content) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) Fail("cannot create", path, errno);
  size_t written = 0;
  while (written < content.size()) {
    const ssize_t n = ::write(fd, content.data() + written, content.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int error = errno;
      ::close(fd);
      Fail("cannot write", path, error);
    }
    written += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const int error = errno;
    ::close(fd);
    Fail("cannot sync", path, error);
  }
  if (::close(fd) != 0) Fail("cannot close", path, errno);
}

void SyncDirectory(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;  // best effort: the rename itself is atomic
  ::fsync(fd);
  ::close(fd);
}

std::string UniqueSuffix() {
  static std::atomic<uint64_t> counter{0};
  return std::to_string(::getpid()) + "-" + std::to_string(++counter);
}

}  // namespace

void WriteFileAtomically(const std::filesystem::path& path, const std::string& content) {
  const std::filesystem::path temporary =
      path.parent_path() / (std::string(kIncomingPrefix) + path.filename().string() + "-" + UniqueSuffix());
  try {
    WriteAndSync(temporary, content);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw;
  }
  if (::rename(temporary.c_str(), path.c_str()) != 0) {
    const int error = errno;
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    Fail("cannot rename into", path, error);
  }
  SyncDirectory(path.parent_path());
}

ArtifactStore::ArtifactStore(std::filesystem::path data_dir) : data_dir_(std::move(data_dir)) {
  std::error_code error;
  std::filesystem::create_directories(data_dir_ / kResults, error);
  if (error) throw ArtifactError("cannot create " + (data_dir_ / kResults).string() + ": " + error.message());
}

std::pair<std::string, int64_t> ArtifactStore::Write(const std::string& id,
                                                     const std::vector<JobFile>& files) {
  const std::filesystem::path results = data_dir_ / kResults;
  const std::filesystem::path incoming = results / (kIncomingPrefix + id + "-" + UniqueSuffix());
  const std::filesystem::path final_dir = results / id;
  std::error_code error;
  int64_t bytes = 0;
  try {
    std::filesystem::create_directory(incoming, error);
    if (error) throw ArtifactError("cannot create " + incoming.string() + ": " + error.message());
    for (const JobFile& file : files) {
      WriteAndSync(incoming / file.name, file.content);
      bytes += static_cast<int64_t>(file.content.size());
    }
    SyncDirectory(incoming);
    std::filesystem::remove_all(final_dir, error);  // an earlier, interrupted attempt's result
    if (::rename(incoming.c_str(), final_dir.c_str()) != 0) Fail("cannot rename into", final_dir, errno);
  } catch (...) {
    std::filesystem::remove_all(incoming, error);
    throw;
  }
  SyncDirectory(results);
  return {std::string(kResults) + "/" + id, bytes};
}

std::optional<std::string> ArtifactStore::Read(const std::string& directory,
                                               const std::string& name) const {
  const std::filesystem::path path = data_dir_ / directory / name;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  std::string content;
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    content.append(buffer, static_cast<size_t>(n));
  }
  ::close(fd);
  return content;
}

void ArtifactStore::Remove(const std::string& directory) const {
  if (directory.empty()) return;
  std::error_code ignored;
  std::filesystem::remove_all(data_dir_ / directory, ignored);
}

void ArtifactStore::RemoveIncomplete(std::chrono::seconds min_age) const {
  std::error_code error;
  const auto now = std::filesystem::file_time_type::clock::now();
  for (const auto& entry : std::filesystem::directory_iterator(data_dir_ / kResults, error)) {
    if (entry.path().filename().string().starts_with(kIncomingPrefix)) {
      std::error_code age_error;
      const auto written = std::filesystem::last_write_time(entry.path(), age_error);
      if (min_age.count() > 0 && (age_error || now - written < min_age)) continue;
      std::error_code ignored;
      std::filesystem::remove_all(entry.path(), ignored);
    }
  }
}

}  // namespace dlcc::jobs
