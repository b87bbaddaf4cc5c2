#include "jobs/archive.h"

#include <archive.h>
#include <archive_entry.h>

#include <map>
#include <sstream>

#include "engine/util/demand.h"
#include "jobs/artifacts.h"

namespace dlcc::jobs {

namespace internal {
// clients/dashboard/dist/report.html.in, compiled in (jobs/CMakeLists.txt).
extern const char* const kReportTemplate;
}  // namespace internal

namespace {

constexpr std::string_view kDataPlaceholder = "@DLCC_DATA@";

bool IsPlainName(const std::string& name) {
  if (name.empty() || name.front() == '/' || name.size() > 200) return false;
  std::istringstream parts(name);
  for (std::string part; std::getline(parts, part, '/');) {
    if (part.empty() || part == "." || part == "..") return false;
  }
  return true;
}

}  // namespace

std::string JobReportHtml(const std::string& data_json) {
  std::string html = internal::kReportTemplate;
  const size_t at = html.find(kDataPlaceholder);
  DLCC_DEMAND(at != std::string::npos);
  // Inside <script> the JSON must not contain "</" or "<!--": every '<' (it can only stand in a
  // JSON string) becomes the JSON escape \u003c, which parses back to the same text.
  std::string data;
  data.reserve(data_json.size() + 64);
  for (const char c : data_json) {
    if (c == '<') {
      data += "\\u003c";
    } else {
      data += c;
    }
  }
  html.replace(at, kDataPlaceholder.size(), data);
  return html;
}

std::string DescribeResultFile(const std::string& name) {
  static const std::map<std::string, std::string> kDescriptions = {
      {"job.json", "the job description exactly as it was accepted (dlcc.job/1)"},
      {"result.json",
       "the whole result (dlcc.result/1, schemas/result.schema.json): given-path DLCC with its "
       "certificate, optimal DLCC per start, agreement, verification, refinement, Ipopt "
       "cross-check, timings"},
      {"given_path_series.csv",
       "the given path sampled in time: t, joint angles, velocities, accelerations, jerks, "
       "torques with their speed-dependent bounds, ZMP with its bounds, end-effector position"},
      {"optimal_trajectory.csv",
       "the best start's optimal trajectory on the Euler grid, a row per node: t; q, q' per "
       "joint; of the interval from that node q'', tau with its torque-speed bounds and the mean "
       "jerk per joint; with a support the ground force, the ZMP (empty where the ground would "
       "pull) and its bounds; the end-effector position. The last node has no interval: those "
       "cells are empty"},
      {"refined_trajectory.csv",
       "the refined optimum (the headline when verified), the same columns as "
       "optimal_trajectory.csv on the continuous model's grid"},
      {"optimal_history.csv", "the ILP's iteration history of every start: DLCC, step, defect"},
      {"README.txt", "this file"},
      {"report.html",
       "the offline report: open it in a browser (no network needed) for the plots of the "
       "dashboard's job page"},
  };
  auto it = kDescriptions.find(name);
  return it == kDescriptions.end() ? std::string() : it->second;
}

std::string JobArchiveReadme(const std::string& job_id, const std::vector<std::string>& files) {
  std::ostringstream text;
  text << "dlcc result archive of job " << job_id << "\n\n"
       << "Units are SI (m, s, rad, kg, N m) unless a column name says otherwise.\n\n";
  for (const std::string& name : files) {
    const std::string description = DescribeResultFile(name);
    text << name << "\n    " << (description.empty() ? "a result file" : description) << "\n";
  }
  return text.str();
}

void WriteTarGz(const std::filesystem::path& path, const std::string& root,
                const std::vector<JobFile>& members, int64_t mtime_s) {
  DLCC_DEMAND(IsPlainName(root));
  for (const JobFile& member : members) DLCC_DEMAND(IsPlainName(member.name));
  // Built in memory (results are megabytes at most), then written atomically.
  std::string bytes;
  archive* writer = archive_write_new();
  DLCC_DEMAND(writer != nullptr);
  auto fail = [&](const std::string& what) {
    const std::string message = what + ": " + (archive_error_string(writer) != nullptr ? archive_error_string(writer) : "unknown");
    archive_write_free(writer);
    throw ArtifactError("archive " + path.string() + ": " + message);
  };
  if (archive_write_add_filter_gzip(writer) != ARCHIVE_OK ||
      archive_write_set_format_pax_restricted(writer) != ARCHIVE_OK) {
    fail("cannot set up gzip/pax");
  }
  auto open = [](archive*, void*) -> int { return ARCHIVE_OK; };
  auto write = [](archive*, void* out, const void* buffer, size_t length) -> la_ssize_t {
    static_cast<std::string*>(out)->append(static_cast<const char*>(buffer), length);
    return static_cast<la_ssize_t>(length);
  };
  auto close = [](archive*, void*) -> int { return ARCHIVE_OK; };
  // Default block padding to 10240 bytes is pointless for a compressed stream.
  archive_write_set_bytes_in_last_block(writer, 1);
  if (archive_write_open(writer, &bytes, open, write, close) != ARCHIVE_OK) fail("cannot open");
  for (const JobFile& member : members) {
    archive_entry* entry = archive_entry_new();
    archive_entry_set_pathname(entry, (root + "/" + member.name).c_str());
    archive_entry_set_size(entry, static_cast<la_int64_t>(member.content.size()));
    archive_entry_set_filetype(entry, AE_IFREG);
    archive_entry_set_perm(entry, 0644);
    archive_entry_set_mtime(entry, mtime_s, 0);
    const bool ok = archive_write_header(writer, entry) == ARCHIVE_OK &&
                    archive_write_data(writer, member.content.data(), member.content.size()) ==
                        static_cast<la_ssize_t>(member.content.size());
    archive_entry_free(entry);
    if (!ok) fail("cannot add " + member.name);
  }
  if (archive_write_close(writer) != ARCHIVE_OK) fail("cannot finish");
  archive_write_free(writer);
  WriteFileAtomically(path, bytes);
}

}  // namespace dlcc::jobs
