// Sweep summaries: per-group statistics over seeds and the tables written from them (runs.csv,
// summary.csv, summary.md, summary.h5). Columns come from io/record_schema.hpp.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "dobibs/core/version.hpp"
#include "dobibs/io/atomic_file.hpp"
#include "dobibs/io/h5_trace.hpp"
#include "dobibs/io/record_schema.hpp"
#include "records.hpp"

namespace dobibs {

namespace fs = std::filesystem;
using records::fmt17;

double t_quantile_975(long dof) {
  static const double table[] = {0,      12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365,
                                 2.306,  2.262,  2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
                                 2.120,  2.110,  2.101, 2.093, 2.086, 2.080, 2.074, 2.069,
                                 2.064,  2.060,  2.056, 2.052, 2.048, 2.045, 2.042};
  if (dof < 1) return NAN;
  if (dof <= 30) return table[dof];
  // Cornish-Fisher expansion around the normal quantile 1.959964.
  const double z = 1.959963985, n = static_cast<double>(dof);
  return z + (z * z * z + z) / (4 * n) + (5 * std::pow(z, 5) + 16 * z * z * z + 3 * z) / (96 * n * n);
}

namespace {

/// Mean of each aggregate field that is the mean of a metric, then the RMSE spread.
void fill_statistics(Aggregate& a, const std::vector<const RunRecord*>& ok) {
  a.n = static_cast<long>(ok.size());
  if (a.n == 0) return;
  const double n = static_cast<double>(a.n);
  for (const auto& af : aggregate_fields()) {
    if (!af.mean_of) continue;
    const MetricField* m = find_metric_field(af.mean_of);
    double sum = 0;
    for (auto* r : ok) sum += m->get(r->metrics);
    af.field.set(a, sum / n);
  }
  if (a.n > 1) {
    double ss = 0;
    for (auto* r : ok) ss += (r->metrics.rmse - a.mean) * (r->metrics.rmse - a.mean);
    a.stddev = std::sqrt(ss / (n - 1));
    a.ci95 = t_quantile_975(a.n - 1) * a.stddev / std::sqrt(n);
  }
}

}  // namespace

std::vector<Aggregate> aggregate(const SweepSpec& spec, const std::map<long, RunRecord>& runs) {
  std::vector<Aggregate> out;
  const int G = grid_size(spec);
  for (int sc = 0; sc < static_cast<int>(spec.scenarios.size()); ++sc)
    for (int g = 0; g < G; ++g)
      for (auto c : spec.controllers) {
        Aggregate a;
        a.scenario = spec.scenarios[sc].name;
        a.grid_index = g;
        a.grid = grid_label(spec, g);
        a.controller = display_name(c);
        std::vector<const RunRecord*> ok;
        for (const auto& [i, r] : runs) {
          if (r.spec.scenario != sc || r.spec.grid != g || r.spec.controller != c) continue;
          if (r.status == "ok" && std::isfinite(r.metrics.rmse))
            ok.push_back(&r);
          else
            ++a.failed;
        }
        // Sum in seed order so the result does not depend on which shard ran what.
        std::sort(ok.begin(), ok.end(), [](auto* x, auto* y) { return x->spec.index < y->spec.index; });
        fill_statistics(a, ok);
        out.push_back(a);
      }
  return out;
}

namespace {

std::string csv_str(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

H5Column column(const std::string& name, const std::string& unit, bool is_string) {
  H5Column c;
  c.name = name;
  c.units = unit;
  c.is_string = is_string;
  return c;
}

/// runs.csv and the /runs group of summary.h5.
H5Group write_runs_table(const std::string& dir, const SweepSpec& spec,
                         const std::map<long, RunRecord>& runs) {
  const auto& cols = records::run_columns();
  std::ostringstream csv;
  H5Group group{"runs", {}};
  for (size_t k = 0; k < cols.size(); ++k) {
    csv << (k ? "," : "") << cols[k].name;
    group.columns.push_back(column(cols[k].name, cols[k].unit, cols[k].is_string));
  }
  csv << "\n";
  for (const auto& [i, r] : runs) {
    for (size_t k = 0; k < cols.size(); ++k) {
      H5Column& h = group.columns[k];
      csv << (k ? "," : "");
      if (cols[k].text) {
        const std::string t = cols[k].text(r, spec);
        csv << csv_str(t);
        if (h.is_string)
          h.strings.push_back(t);
        else
          h.numbers.push_back(std::strtod(t.c_str(), nullptr));
      } else {
        const double v = cols[k].number(r);
        csv << fmt17(v);
        h.numbers.push_back(v);
      }
    }
    csv << "\n";
  }
  write_file_atomic((fs::path(dir) / "runs.csv").string(), csv.str());
  return group;
}

/// summary.csv and the /aggregates group of summary.h5.
H5Group write_aggregates_table(const std::string& dir, const std::vector<Aggregate>& aggs) {
  std::ostringstream csv;
  H5Group group{"aggregates",
                {column("scenario", "", true), column("grid", "", false),
                 column("grid_label", "", true), column("controller", "", true)}};
  for (const auto& af : aggregate_fields())
    group.columns.push_back(column(af.field.name, af.field.unit, false));
  for (size_t k = 0; k < group.columns.size(); ++k) csv << (k ? "," : "") << group.columns[k].name;
  csv << "\n";
  for (const auto& a : aggs) {
    csv << csv_str(a.scenario) << "," << a.grid_index << "," << csv_str(a.grid) << ","
        << a.controller;
    group.columns[0].strings.push_back(a.scenario);
    group.columns[1].numbers.push_back(a.grid_index);
    group.columns[2].strings.push_back(a.grid);
    group.columns[3].strings.push_back(a.controller);
    size_t k = 4;
    for (const auto& af : aggregate_fields()) {
      const double v = af.field.get(a);
      if (af.field.kind == Field<Aggregate>::Kind::kCount)
        csv << "," << static_cast<long>(v);
      else
        csv << "," << fmt17(v);
      group.columns[k++].numbers.push_back(v);
    }
    csv << "\n";
  }
  write_file_atomic((fs::path(dir) / "summary.csv").string(), csv.str());
  return group;
}

/// summary.md: the table a reader looks at first (a chosen subset of the aggregates).
std::string markdown_summary(const SweepSpec& spec, const std::map<long, RunRecord>& runs,
                             const std::vector<Aggregate>& aggs) {
  std::ostringstream md;
  char buf[512];
  md << "# Sweep `" << spec.name << "`\n\n";
  const long expected = static_cast<long>(expand(spec).size());
  md << runs.size() << " of " << expected << " runs complete; RMSE of ||p - p_d|| over each "
     << "run's steady-state window, mean ± 95% confidence half-width (Student t) over seeds.\n\n";
  const bool paper = !spec.paper_rmse.empty();
  md << "| scenario | grid point | controller | n | failed | RMSE mean [m] | ± 95% CI [m] | std [m] "
     << "| rotor saturation | " << (paper ? "paper Table 1 [m] |" : "") << "\n";
  md << "|---|---|---|---|---|---|---|---|---|" << (paper ? "---|" : "") << "\n";
  for (const auto& a : aggs) {
    std::snprintf(buf, sizeof buf, "| %s | %s | %s | %ld | %ld | %.5f | %.5f | %.5f | %.3f |",
                  a.scenario.c_str(), a.grid.c_str(), a.controller.c_str(), a.n, a.failed, a.mean,
                  a.ci95, a.stddev, a.saturation_mean);
    md << buf;
    if (paper) {
      auto it = spec.paper_rmse.find(a.controller);
      if (it != spec.paper_rmse.end()) {
        std::snprintf(buf, sizeof buf, " %.6g |", it->second);
        md << buf;
      } else {
        md << " |";
      }
    }
    md << "\n";
  }
  std::vector<const RunRecord*> fails;
  for (const auto& [i, r] : runs)
    if (r.status != "ok") fails.push_back(&r);
  if (!fails.empty()) {
    md << "\n## Failed runs (" << fails.size() << ")\n\n| run | status | reason | t_end [s] |\n|---|---|---|---|\n";
    for (auto* r : fails) {
      std::snprintf(buf, sizeof buf, "| %s | %s | %s | %.3f |\n", r->spec.id.c_str(),
                    r->status.c_str(), r->reason.c_str(), r->t_end);
      md << buf;
    }
  }
  if (static_cast<long>(runs.size()) < expected) {
    md << "\n" << expected - static_cast<long>(runs.size()) << " runs are missing.\n";
  }
  return md.str();
}

}  // namespace

std::string write_summaries(const std::string& dir, const SweepSpec& spec,
                            const std::map<long, RunRecord>& runs) {
  const auto aggs = aggregate(spec, runs);
  H5Group runs_group = write_runs_table(dir, spec, runs);
  H5Group aggregates_group = write_aggregates_table(dir, aggs);
  const std::string md = markdown_summary(spec, runs, aggs);
  write_file_atomic((fs::path(dir) / "summary.md").string(), md);
  write_table_h5((fs::path(dir) / "summary.h5").string(), {runs_group, aggregates_group},
                 {{"sweep", spec.name}, {"sweep_yaml", spec.text}, {"code_version", version_string()}});
  return md;
}

}  // namespace dobibs
