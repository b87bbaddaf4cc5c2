#include "jobs/sweep_report.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

namespace dlcc::jobs {
namespace {

std::string Escape(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Text(const nlohmann::json& value) {
  if (value.is_null()) return "-";
  if (value.is_string()) return value.get<std::string>();
  if (value.is_number_float()) {
    std::ostringstream s;
    s.precision(5);
    s << value.get<double>();
    return s.str();
  }
  return value.dump();
}

struct Series {
  const char* key;
  const char* label;
  const char* colour;
};
constexpr Series kSeries[] = {{"dlcc_given_path_kg", "DLCC I (given path)", "#1f6fd0"},
                              {"dlcc_optimal_kg", "DLCC II (Euler)", "#d03a2f"},
                              {"dlcc_refined_kg", "refined", "#2f9a3a"}};

// One SVG scatter plot: each series' DLCC against the parameter's value, one point per job.
std::string Plot(const nlohmann::json& rows, const std::string& pointer) {
  double x0 = INFINITY, x1 = -INFINITY, y1 = 0;
  for (const auto& row : rows) {
    const nlohmann::json& x = row["values"].value(pointer, nlohmann::json());
    if (!x.is_number()) return "";
    x0 = std::min(x0, x.get<double>());
    x1 = std::max(x1, x.get<double>());
    for (const Series& s : kSeries) {
      if (row[s.key].is_number()) y1 = std::max(y1, row[s.key].get<double>());
    }
  }
  if (!(x1 >= x0) || y1 <= 0) return "";
  if (x1 == x0) x1 = x0 + 1;
  y1 *= 1.08;
  constexpr double kW = 580, kH = 300, kL = 78, kR = 20, kT = 20, kB = 45;
  auto px = [&](double x) { return kL + (x - x0) / (x1 - x0) * (kW - kL - kR); };
  auto py = [&](double y) { return kH - kB - y / y1 * (kH - kT - kB); };
  std::ostringstream svg;
  svg.precision(5);
  svg << "<svg viewBox=\"0 0 " << kW << " " << kH << "\" width=\"" << kW << "\" height=\"" << kH
      << "\" role=\"img\"><rect x=\"" << kL << "\" y=\"" << kT << "\" width=\"" << kW - kL - kR
      << "\" height=\"" << kH - kT - kB << "\" fill=\"none\" stroke=\"#bbb\"/>";
  for (int k = 0; k <= 4; ++k) {
    const double y = y1 * k / 4, x = x0 + (x1 - x0) * k / 4;
    svg << "<text x=\"" << kL - 6 << "\" y=\"" << py(y) + 4 << "\" text-anchor=\"end\">" << y << "</text>"
        << "<text x=\"" << px(x) << "\" y=\"" << kH - kB + 16 << "\" text-anchor=\"middle\">" << x << "</text>";
  }
  svg << "<text x=\"" << (kW + kL) / 2 << "\" y=\"" << kH - 6 << "\" text-anchor=\"middle\">"
      << Escape(pointer) << "</text><text x=\"14\" y=\"" << kH / 2 << "\" transform=\"rotate(-90 14 "
      << kH / 2 << ")\" text-anchor=\"middle\">DLCC (kg)</text>";
  for (const Series& s : kSeries) {
    for (const auto& row : rows) {
      if (!row[s.key].is_number()) continue;
      svg << "<circle cx=\"" << px(row["values"][pointer].get<double>()) << "\" cy=\""
          << py(row[s.key].get<double>()) << "\" r=\"4\" fill=\"" << s.colour << "\"><title>job "
          << row["job_index"] << ": " << s.label << " " << Text(row[s.key]) << " kg</title></circle>";
    }
  }
  svg << "</svg>";
  return svg.str();
}

}  // namespace

std::string SweepReportHtml(const nlohmann::json& summary, const std::string& status) {
  std::ostringstream html;
  const std::string name = summary.value("name", std::string());
  html << "<!doctype html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>dlcc sweep "
       << Escape(summary.value("sweep_id", std::string())) << "</title><style>"
       << "body{font:14px/1.4 system-ui,sans-serif;margin:24px;color:#222}"
       << "table{border-collapse:collapse}td,th{border-bottom:1px solid #ddd;padding:3px 8px;"
          "text-align:right}th{background:#f4f4f4}td.l,th.l{text-align:left}"
       << "svg text{font-size:11px;fill:#444}.legend span{display:inline-block;margin-right:14px}"
       << ".legend i{display:inline-block;width:10px;height:10px;border-radius:5px;margin-right:4px}"
       << "</style></head><body><h1>Sweep " << Escape(summary.value("sweep_id", std::string()))
       << "</h1><p>" << Escape(name) << " &mdash; status <b>" << Escape(status) << "</b>, "
       << summary["rows"].size() << " jobs. This page needs no network.</p>";
  const nlohmann::json& rows = summary["rows"];
  html << "<h2>DLCC against each swept parameter</h2><p class=\"legend\">";
  for (const Series& s : kSeries) html << "<span><i style=\"background:" << s.colour << "\"></i>" << s.label << "</span>";
  html << "</p>";
  for (const auto& pointer : summary["parameters"]) {
    const std::string plot = Plot(rows, pointer.get<std::string>());
    html << "<h3>" << Escape(pointer.get<std::string>()) << "</h3>"
         << (plot.empty() ? "<p>(not numeric: see the table)</p>" : plot);
  }
  html << "<h2>Jobs</h2><table><tr><th>#</th><th class=\"l\">job</th>";
  for (const auto& pointer : summary["parameters"]) html << "<th>" << Escape(pointer.get<std::string>()) << "</th>";
  html << "<th class=\"l\">status</th><th>DLCC I kg</th><th>DLCC II kg</th><th>refined kg</th>"
          "<th>headline kg</th><th class=\"l\">headline is</th><th>run s</th><th class=\"l\">agreement</th></tr>";
  for (const auto& row : rows) {
    html << "<tr><td>" << Text(row["job_index"]) << "</td><td class=\"l\">" << Escape(Text(row["job_id"])) << "</td>";
    for (const auto& pointer : summary["parameters"]) {
      html << "<td>" << Escape(Text(row["values"].value(pointer.get<std::string>(), nlohmann::json()))) << "</td>";
    }
    html << "<td class=\"l\">" << Escape(Text(row["status"])) << "</td>";
    for (const char* key : {"dlcc_given_path_kg", "dlcc_optimal_kg", "dlcc_refined_kg", "headline_dlcc_kg"}) {
      html << "<td>" << Text(row[key]) << "</td>";
    }
    // Which kind of number the headline is, and a warning when the refined optimum did not verify.
    html << "<td class=\"l\">" << Escape(Text(row.value("headline_kind", nlohmann::json())))
         << (row.value("refined_verified", nlohmann::json()) == false ? " (refined not verified)" : "") << "</td>";
    html << "<td>" << Text(row["run_s"]) << "</td>";
    html << "<td class=\"l\">" << Escape(Text(row["agreement"])) << "</td></tr>";
  }
  html << "</table><p>Each job's own archive under jobs/ has its report.html with every figure.</p>"
       << "</body></html>\n";
  return html.str();
}

}  // namespace dlcc::jobs
