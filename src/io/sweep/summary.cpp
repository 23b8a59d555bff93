// Sweep summaries: per-group statistics over seeds and the tables written from them (runs.csv,
// summary.csv, summary.md, summary.h5). Columns come from io/record_schema.hpp.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <tuple>

#include "dobibs/core/version.hpp"
#include "dobibs/io/atomic_file.hpp"
#include "dobibs/io/h5_table.hpp"
#include "dobibs/io/record_schema.hpp"
#include "records.hpp"

namespace dobibs {

namespace fs = std::filesystem;
using records::fmt17;

namespace {

/// Continued fraction of the regularised incomplete beta function I_x(a, b), evaluated with the
/// modified Lentz method; converges quickly for x < (a + 1) / (a + b + 2).
double beta_continued_fraction(double a, double b, double x) {
  constexpr double kTiny = 1e-300, kEps = 4e-16;
  double c = 1.0, d = 1.0 - (a + b) * x / (a + 1.0);
  if (std::fabs(d) < kTiny) d = kTiny;
  d = 1.0 / d;
  double f = d;
  for (int m = 1; m <= 1000; ++m) {
    const double m2 = 2.0 * m;
    // Even step: d_{2m} = m (b - m) x / ((a + 2m - 1)(a + 2m)).
    double num = m * (b - m) * x / ((a + m2 - 1.0) * (a + m2));
    d = 1.0 + num * d;
    c = 1.0 + num / c;
    if (std::fabs(d) < kTiny) d = kTiny;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    f *= d * c;
    // Odd step: d_{2m+1} = -(a + m)(a + b + m) x / ((a + 2m)(a + 2m + 1)).
    num = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1.0));
    d = 1.0 + num * d;
    c = 1.0 + num / c;
    if (std::fabs(d) < kTiny) d = kTiny;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    f *= delta;
    if (std::fabs(delta - 1.0) < kEps) break;
  }
  return f;
}

/// Regularised incomplete beta function I_x(a, b) for a, b > 0 and x in [0, 1].
double incomplete_beta(double a, double b, double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  const double log_front =
      std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
  const double front = std::exp(log_front);
  // Use the symmetry I_x(a, b) = 1 - I_{1-x}(b, a) where the fraction converges slowly.
  if (x < (a + 1.0) / (a + b + 2.0)) return front * beta_continued_fraction(a, b, x) / a;
  return 1.0 - front * beta_continued_fraction(b, a, 1.0 - x) / b;
}

}  // namespace

double student_t_two_sided_p(double t, double dof) {
  if (!std::isfinite(t)) return std::isnan(t) ? NAN : 0.0;
  if (!(dof > 0)) return NAN;
  return incomplete_beta(0.5 * dof, 0.5, dof / (dof + t * t));
}

double t_quantile_975(long dof) {
  if (dof < 1) return NAN;
  // The two-sided p falls monotonically in t: bisect to the last representable bit.
  double lo = 0.0, hi = 16.0;
  while (student_t_two_sided_p(hi, static_cast<double>(dof)) > 0.05) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-15 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (student_t_two_sided_p(mid, static_cast<double>(dof)) > 0.05 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

PairedStatistics paired_statistics(const std::vector<double>& d) {
  PairedStatistics s;
  s.n = static_cast<long>(d.size());
  if (s.n == 0) return s;
  const double n = static_cast<double>(s.n);
  double sum = 0;
  for (double x : d) sum += x;
  s.mean = sum / n;
  if (s.n < 2) return s;
  double ss = 0;
  for (double x : d) ss += (x - s.mean) * (x - s.mean);
  s.stddev = std::sqrt(ss / (n - 1));
  const double se = s.stddev / std::sqrt(n);
  s.ci95 = t_quantile_975(s.n - 1) * se;
  if (se > 0)
    s.p = student_t_two_sided_p(s.mean / se, n - 1);
  else if (s.mean == 0)
    s.p = 1.0;
  return s;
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

namespace {

/// RMSE by seed index of the successful runs of one (scenario, grid point, controller) group.
using SeedRmse = std::map<int, double>;

/// The differences a - b over the seed indices where both runs succeeded (a pair with a failed
/// or non-finite member is left out: it has no difference to average).
PairedStatistics paired_difference(const SeedRmse& a, const SeedRmse& b) {
  std::vector<double> d;
  for (const auto& [k, x] : a)
    if (auto it = b.find(k); it != b.end()) d.push_back(x - it->second);
  return paired_statistics(d);
}

}  // namespace

std::vector<Aggregate> aggregate(const SweepSpec& spec, const std::map<long, RunRecord>& runs) {
  std::vector<Aggregate> out;
  const int G = grid_size(spec);
  const int C = static_cast<int>(spec.controllers.size());
  const int ref_c = spec.paired_reference < 0 ? C - 1 : spec.paired_reference;
  // Group index (scenario, grid point, controller position) -> successful RMSE by seed index.
  std::map<std::tuple<int, int, int>, SeedRmse> by_seed;
  for (int sc = 0; sc < static_cast<int>(spec.scenarios.size()); ++sc)
    for (int g = 0; g < G; ++g)
      for (int ci = 0; ci < C; ++ci) {
        const auto c = spec.controllers[ci];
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
        std::sort(ok.begin(), ok.end(),
                  [](auto* x, auto* y) { return x->spec.index < y->spec.index; });
        fill_statistics(a, ok);
        auto& seeds = by_seed[{sc, g, ci}];
        for (auto* r : ok) seeds[r->spec.seed_index] = r->metrics.rmse;
        out.push_back(a);
      }
  // Paired differences, in the same order as `out`.
  size_t k = 0;
  for (int sc = 0; sc < static_cast<int>(spec.scenarios.size()); ++sc)
    for (int g = 0; g < G; ++g)
      for (int ci = 0; ci < C; ++ci, ++k) {
        Aggregate& a = out[k];
        const SeedRmse& mine = by_seed[{sc, g, ci}];
        if (ci != ref_c) {
          const auto d = paired_difference(mine, by_seed[{sc, g, ref_c}]);
          a.ref_pairs = d.n;
          a.ref_diff_mean = d.mean;
          a.ref_diff_ci95 = d.ci95;
          a.ref_diff_p = d.p;
        }
        if (g != spec.grid_reference) {
          const auto d = paired_difference(mine, by_seed[{sc, spec.grid_reference, ci}]);
          a.grid_pairs = d.n;
          a.grid_diff_mean = d.mean;
          a.grid_diff_ci95 = d.ci95;
          a.grid_diff_p = d.p;
        }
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

/// runs.csv (into `csv`) and the /runs group of summary.h5.
H5Group runs_table(std::ostringstream& csv, const SweepSpec& spec,
                   const std::map<long, RunRecord>& runs) {
  const auto& cols = records::run_columns();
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
  return group;
}

/// summary.csv (into `csv`) and the /aggregates group of summary.h5.
H5Group aggregates_table(std::ostringstream& csv, const std::vector<Aggregate>& aggs) {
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
  return group;
}

std::string reference_controller(const SweepSpec& spec) {
  return display_name(spec.controllers[spec.paired_reference < 0 ? spec.controllers.size() - 1
                                                                 : spec.paired_reference]);
}

/// "| pairs | mean | ± CI | p |" cells of one paired difference.
std::string paired_cells(long pairs, double mean, double ci95, double p) {
  char buf[160];
  std::snprintf(buf, sizeof buf, " %ld | %+.5f | %.5f | %.3g |", pairs, mean, ci95, p);
  return buf;
}

/// The paired differences of summary.md: against the reference controller, then (with a grid)
/// against the reference grid point.
std::string paired_markdown(const SweepSpec& spec, const std::vector<Aggregate>& aggs) {
  std::ostringstream md;
  const std::string ref = reference_controller(spec);
  if (spec.controllers.size() > 1) {
    md << "\n## Paired differences against " << ref << "\n\n"
       << "RMSE of each controller minus " << ref << "'s on the same seed index (same wind and "
       << "noise), over the seeds where both succeeded; mean ± 95% confidence half-width "
       << "(Student t) and the two-sided paired t-test p-value.\n\n"
       << "| scenario | grid point | difference | pairs | mean [m] | ± 95% CI [m] | p |\n"
       << "|---|---|---|---|---|---|---|\n";
    for (const auto& a : aggs)
      if (a.controller != ref)
        md << "| " << a.scenario << " | " << a.grid << " | " << a.controller << " − " << ref << " |"
           << paired_cells(a.ref_pairs, a.ref_diff_mean, a.ref_diff_ci95, a.ref_diff_p) << "\n";
  }
  if (grid_size(spec) > 1) {
    const std::string gref = grid_label(spec, spec.grid_reference);
    md << "\n## Paired differences against grid point " << gref << "\n\n"
       << "RMSE at each grid point minus the same controller's at " << gref
       << " on the same seed index.\n\n"
       << "| scenario | controller | grid point | pairs | mean [m] | ± 95% CI [m] | p |\n"
       << "|---|---|---|---|---|---|---|\n";
    for (const auto& a : aggs)
      if (a.grid_index != spec.grid_reference)
        md << "| " << a.scenario << " | " << a.controller << " | " << a.grid << " |"
           << paired_cells(a.grid_pairs, a.grid_diff_mean, a.grid_diff_ci95, a.grid_diff_p) << "\n";
  }
  return md.str();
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
  md << "| scenario | grid point | controller | n | failed | RMSE mean [m] | ± 95% CI [m] | std "
        "[m] "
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
  md << paired_markdown(spec, aggs);
  std::vector<const RunRecord*> fails;
  for (const auto& [i, r] : runs)
    if (r.status != "ok") fails.push_back(&r);
  if (!fails.empty()) {
    md << "\n## Failed runs (" << fails.size()
       << ")\n\n| run | status | reason | t_end [s] |\n|---|---|---|---|\n";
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
  std::ostringstream runs_csv, summary_csv;
  const H5Group runs_group = runs_table(runs_csv, spec, runs);
  const H5Group aggregates_group = aggregates_table(summary_csv, aggs);
  const std::string md = markdown_summary(spec, runs, aggs);
  // The four files are one summary (the Python reader takes summary.h5 when it is there, the
  // CSVs otherwise): each is written and flushed to its temporary file, and only then are they
  // renamed into place, so a failed write leaves the previous four, never a mix.
  const std::string h5_path = (fs::path(dir) / "summary.h5").string();
  AtomicFile runs_file((fs::path(dir) / "runs.csv").string()),
      summary_file((fs::path(dir) / "summary.csv").string()),
      md_file((fs::path(dir) / "summary.md").string()), h5_file(h5_path);
  const std::string runs_text = runs_csv.str(), summary_text = summary_csv.str();
  runs_file.append(runs_text.data(), runs_text.size());
  summary_file.append(summary_text.data(), summary_text.size());
  md_file.append(md.data(), md.size());
  append_table_h5(h5_file, h5_path, {runs_group, aggregates_group},
                  {{"sweep", spec.name},
                   {"sweep_yaml", spec.text},
                   {"code_version", version_string()},
                   {"paired_reference", reference_controller(spec)},
                   {"grid_reference", grid_label(spec, spec.grid_reference)}});
  for (AtomicFile* f : {&runs_file, &summary_file, &md_file, &h5_file}) f->flush();
  for (AtomicFile* f : {&runs_file, &summary_file, &md_file, &h5_file}) f->commit(nullptr, 0);
  return md;
}

}  // namespace dobibs
