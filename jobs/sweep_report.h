// report.html of a sweep archive: one self-contained page (no script, no network) with the
// DLCC I, II and refined of every job plotted against each numeric swept parameter (inline SVG)
// and the summary table. Each job's own archive inside carries the full job report.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace dlcc::jobs {

// `summary`: JobService::SweepSummary's document; `status`: the sweep's derived status.
std::string SweepReportHtml(const nlohmann::json& summary, const std::string& status);

}  // namespace dlcc::jobs
