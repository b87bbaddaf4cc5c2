// Result files of finished jobs, kept in the data directory beside the database:
//   <data>/results/<job id>/result.json, the CSV series, job.json, and archive.tar.gz once asked.
// A job's folder appears whole or not at all: files are written and synced in a temporary
// folder that is then renamed into place, so a crash never leaves half a result that the
// database points to. Thread-safe (no shared state beyond the file system).
#pragma once

#include <cstdint>
#include <chrono>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "jobs/job_runner.h"

namespace dlcc::jobs {

class ArtifactError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Writes `content` to `path` through a synced temporary file and a rename. Throws ArtifactError.
void WriteFileAtomically(const std::filesystem::path& path, const std::string& content);

class ArtifactStore {
 public:
  explicit ArtifactStore(std::filesystem::path data_dir);

  // Writes the files into results/<id>/, replacing what a crashed earlier attempt left there.
  // Returns the folder relative to the data directory and the bytes written. Throws
  // ArtifactError (e.g. the disk is full); then nothing is left behind.
  std::pair<std::string, int64_t> Write(const std::string& id, const std::vector<JobFile>& files);
  // A file of a stored result; none when missing.
  std::optional<std::string> Read(const std::string& directory, const std::string& name) const;
  std::filesystem::path Resolve(const std::string& directory) const { return data_dir_ / directory; }
  void Remove(const std::string& directory) const;
  // Leftovers of writes interrupted by a crash (temporary folders); removed at start-up.
  // Only folders older than `min_age` (several instances sharing one data directory must not
  // remove a folder another one is writing right now); zero removes all.
  void RemoveIncomplete(std::chrono::seconds min_age = std::chrono::seconds(0)) const;

 private:
  std::filesystem::path data_dir_;
};

}  // namespace dlcc::jobs
