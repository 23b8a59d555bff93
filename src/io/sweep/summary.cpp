// Sweep summaries: per-group statistics over seeds (statistics.cpp for the tests and intervals)
// and the tables written from them (runs.csv, summary.csv, summary.md, summary.h5), in one pass
// over the records in run order. Columns come from io/record_schema.hpp.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numeric>
#include <tuple>

#include "../h5_table.hpp"
#include "../schema.hpp"
#include "dobibs/core/interrupt.hpp"
#include "dobibs/core/version.hpp"
#include "dobibs/io/atomic_file.hpp"
#include "dobibs/io/record_schema.hpp"
#include "lock.hpp"
#include "records.hpp"

namespace dobibs {

namespace fs = std::filesystem;
using records::fmt17;

namespace {

// ---------------------------------------------------------------------------------------------
// The grid values as columns: a number per axis whose values are all numbers, one column per
// component (key[0], key[1], ...) for an axis of equally long lists of numbers, the value's
// one-line YAML text otherwise.

struct GridColumn {
  std::string name;
  int axis = 0;
  bool is_string = false;
  std::vector<double> numbers;     ///< per value index of the axis
  std::vector<std::string> texts;  ///< per value index: the string, or the number's CSV text
  std::size_t width = 1;
};

bool number_of(const ConfigNode& n, double& out) {
  if (n.kind != ConfigNode::Kind::kScalar) return false;
  bool ok = false;
  out = schema::parse_double(n, &ok);
  return ok;
}

std::vector<GridColumn> grid_columns(const SweepSpec& spec) {
  std::vector<GridColumn> out;
  for (int a = 0; a < static_cast<int>(spec.grid.size()); ++a) {
    const GridAxis& axis = spec.grid[a];
    GridColumn scalar{axis.key, a, false, {}, {}, 1};
    bool numeric = true;
    for (const auto& v : axis.values) {
      double x = 0;
      numeric = numeric && number_of(v, x);
      scalar.numbers.push_back(x);
    }
    if (numeric) {
      out.push_back(std::move(scalar));
      continue;
    }
    const std::size_t len =
        axis.values.front().kind == ConfigNode::Kind::kSeq ? axis.values.front().seq.size() : 0;
    bool vectors = len > 0;
    for (const auto& v : axis.values) {
      vectors = vectors && v.kind == ConfigNode::Kind::kSeq && v.seq.size() == len;
      for (std::size_t i = 0; vectors && i < len; ++i) {
        double x = 0;
        vectors = number_of(v.seq[i], x);
      }
    }
    if (vectors) {
      for (std::size_t i = 0; i < len; ++i) {
        GridColumn c{axis.key + "[" + std::to_string(i) + "]", a, false, {}, {}, 1};
        for (const auto& v : axis.values) {
          double x = 0;
          number_of(v.seq[i], x);
          c.numbers.push_back(x);
        }
        out.push_back(std::move(c));
      }
      continue;
    }
    GridColumn text{axis.key, a, true, {}, axis.texts, 1};
    for (const auto& t : text.texts) text.width = std::max(text.width, t.size());
    out.push_back(std::move(text));
  }
  // The numbers' CSV text once per value (the shortest that reads back: 0.1, not
  // 0.10000000000000001), not once per row.
  for (auto& c : out)
    if (!c.is_string)
      for (double v : c.numbers) c.texts.push_back(schema::format_double(v));
  return out;
}

std::string csv_str(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

/// Number of decimal digits of a non-negative value.
std::size_t digits(long v) { return std::to_string(v).size(); }

std::size_t grid_label_width(const SweepSpec& spec) {
  if (spec.grid.empty()) return 1;
  std::size_t w = spec.grid.size() - 1;
  for (const auto& a : spec.grid) {
    std::size_t longest = 0;
    for (const auto& t : a.texts) longest = std::max(longest, t.size());
    w += a.key.size() + 1 + longest;
  }
  return w;
}

// ---------------------------------------------------------------------------------------------
// Failed runs, grouped: one row per (group, status, reason) with its seeds.

struct FailureRow {
  long runs = 0;
  std::vector<int> seeds;  ///< the first few
  double t_min = INFINITY, t_max = -INFINITY;
};
constexpr std::size_t kMaxFailureRows = 1000;
constexpr std::size_t kSeedsShown = 6;

// ---------------------------------------------------------------------------------------------
// The pass over the records.

class Engine {
 public:
  Engine(const SweepSpec& spec, const RecordLookup& records)
      : spec_(spec),
        records_(records),
        S_(spec.seeds),
        C_(static_cast<int>(spec.controllers.size())),
        G_(grid_size(spec)),
        ref_c_(reference_controller(spec)) {
    for (const auto& af : aggregate_fields())
      if (af.mean_of) {
        mean_fields_.push_back(&af);
        mean_metrics_.push_back(find_metric_field(af.mean_of));
      }
  }

  /// Visit every run in index order (`row` for each record present), then compute the Holm
  /// adjustments. Fills stats() in group order.
  void run(const std::function<void(const RunRecord&)>& row) {
    stats_.assign(spec_.scenarios.size() * static_cast<std::size_t>(G_) * C_, AggregateStats{});
    std::vector<double> x(static_cast<std::size_t>(S_) * C_), ref_x(x.size());
    std::vector<char> ok(x.size()), ref_ok(x.size());
    std::vector<double> d;
    d.reserve(static_cast<std::size_t>(S_));
    RunRecord rec;
    for (int sc = 0; sc < static_cast<int>(spec_.scenarios.size()); ++sc) {
      // The reference grid point's RMSEs first: every other point is paired with them.
      read_block(sc, spec_.grid_reference, ref_x, ref_ok, nullptr);
      for (int g = 0; g < G_; ++g) {
        std::vector<Acc> acc(C_, Acc{0, 0, std::vector<double>(mean_fields_.size(), 0.0)});
        read_block(sc, g, x, ok, [&](const RunRecord& r, bool good) {
          row(r);
          if (r.status != "ok") note_failure(r);
          Acc& a = acc[r.spec.controller_index];
          if (!good) {
            ++a.failed;
            return;
          }
          ++a.n;
          for (std::size_t f = 0; f < mean_metrics_.size(); ++f)
            a.sums[f] += mean_metrics_[f]->get(r.metrics);
        });
        for (int c = 0; c < C_; ++c) {
          AggregateStats& st = stats_[static_cast<std::size_t>((sc * G_ + g) * C_ + c)];
          finish_group(st, acc[c], x, ok, c);
          if (c != ref_c_) {
            d.clear();
            for (int k = 0; k < S_; ++k)
              if (ok[k * C_ + c] && ok[k * C_ + ref_c_])
                d.push_back(x[k * C_ + c] - x[k * C_ + ref_c_]);
            const auto p = paired_statistics(d);
            st.ref_pairs = p.n;
            st.ref_diff_mean = p.mean;
            st.ref_diff_ci95 = p.ci95;
            st.ref_diff_p = p.p;
          }
          if (g != spec_.grid_reference) {
            d.clear();
            for (int k = 0; k < S_; ++k)
              if (ok[k * C_ + c] && ref_ok[k * C_ + c])
                d.push_back(x[k * C_ + c] - ref_x[k * C_ + c]);
            const auto p = paired_statistics(d);
            st.grid_pairs = p.n;
            st.grid_diff_mean = p.mean;
            st.grid_diff_ci95 = p.ci95;
            st.grid_diff_p = p.p;
          }
        }
      }
    }
    std::vector<double> ref_p, grid_p;
    for (const auto& st : stats_) {
      ref_p.push_back(st.ref_diff_p);
      grid_p.push_back(st.grid_diff_p);
    }
    ref_p = holm_adjust(ref_p);
    grid_p = holm_adjust(grid_p);
    for (std::size_t i = 0; i < stats_.size(); ++i) {
      stats_[i].ref_diff_p_holm = ref_p[i];
      stats_[i].grid_diff_p_holm = grid_p[i];
    }
  }

  const std::vector<AggregateStats>& stats() const { return stats_; }
  /// The group's statistics with its labels.
  Aggregate aggregate(std::size_t group) const {
    Aggregate a;
    static_cast<AggregateStats&>(a) = stats_[group];
    const long c = static_cast<long>(group) % C_;
    const long g = static_cast<long>(group) / C_ % G_;
    const long sc = static_cast<long>(group) / C_ / G_;
    a.scenario = spec_.scenarios[sc].name;
    a.grid_index = static_cast<int>(g);
    a.grid = grid_label(spec_, a.grid_index);
    a.controller = spec_.controllers[c].label;
    return a;
  }
  const std::map<std::tuple<long, std::string, std::string>, FailureRow>& failures() const {
    return failures_;
  }
  long failures_not_listed() const { return failures_not_listed_; }

 private:
  struct Acc {
    long n, failed;
    std::vector<double> sums;  ///< per mean_of field, over the successful runs in seed order
  };

  /// The RMSE of every run of one grid point (seed-major, controller fastest) and whether it
  /// succeeded; `each` gets every record present, in index order.
  void read_block(int sc, int g, std::vector<double>& x, std::vector<char>& ok,
                  const std::function<void(const RunRecord&, bool)>& each) {
    RunRecord rec;
    const long first = (static_cast<long>(sc) * G_ + g) * S_ * C_;
    for (long j = 0; j < static_cast<long>(S_) * C_; ++j) {
      if (j % 4096 == 0) check_interrupt("writing the sweep's summaries");
      ok[j] = 0;
      x[j] = NAN;
      if (!records_(first + j, rec)) continue;
      const bool good = rec.status == "ok" && std::isfinite(rec.metrics.rmse);
      ok[j] = good;
      x[j] = rec.metrics.rmse;
      if (each) each(rec, good);
    }
  }

  void finish_group(AggregateStats& st, const Acc& a, const std::vector<double>& x,
                    const std::vector<char>& ok, int c) {
    st.n = a.n;
    st.failed = a.failed;
    if (a.n == 0) return;
    const double n = static_cast<double>(a.n);
    Aggregate tmp;
    static_cast<AggregateStats&>(tmp) = st;
    for (std::size_t f = 0; f < mean_fields_.size(); ++f)
      mean_fields_[f]->field.set(tmp, a.sums[f] / n);
    st = tmp;
    if (a.n > 1) {
      double ss = 0;
      for (int k = 0; k < S_; ++k)
        if (ok[k * C_ + c]) ss += (x[k * C_ + c] - st.mean) * (x[k * C_ + c] - st.mean);
      st.stddev = std::sqrt(ss / (n - 1));
      st.ci95 = t_quantile_975(a.n - 1) * st.stddev / std::sqrt(n);
    }
  }

  void note_failure(const RunRecord& r) {
    auto key = std::make_tuple(group_index(spec_, r.spec), r.status, r.reason);
    auto it = failures_.find(key);
    if (it == failures_.end()) {
      if (failures_.size() >= kMaxFailureRows) {
        ++failures_not_listed_;
        return;
      }
      it = failures_.emplace(std::move(key), FailureRow{}).first;
    }
    FailureRow& f = it->second;
    ++f.runs;
    if (f.seeds.size() < kSeedsShown) f.seeds.push_back(r.spec.seed_index);
    f.t_min = std::min(f.t_min, r.t_end);
    f.t_max = std::max(f.t_max, r.t_end);
  }

  const SweepSpec& spec_;
  const RecordLookup& records_;
  const int S_, C_, G_, ref_c_;
  std::vector<const AggregateField*> mean_fields_;
  std::vector<const MetricField*> mean_metrics_;
  std::vector<AggregateStats> stats_;
  std::map<std::tuple<long, std::string, std::string>, FailureRow> failures_;
  long failures_not_listed_ = 0;
};

// ---------------------------------------------------------------------------------------------
// The files.

/// A cell of a Markdown table: the number in `fmt`, or empty when it is NaN.
std::string md_cell(double v, const char* fmt) {
  if (std::isnan(v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

/// Markdown text streamed to its temporary file; the first kKept bytes are also kept (what
/// write_summaries returns).
class MdOut {
 public:
  explicit MdOut(std::FILE* f) : f_(f) {}
  MdOut& operator<<(const std::string& s) {
    std::fwrite(s.data(), 1, s.size(), f_);
    if (kept_.size() + s.size() > kKept) truncated_ = true;
    kept_.append(s, 0, std::min(s.size(), kKept - std::min(kKept, kept_.size())));
    return *this;
  }
  std::string text(const std::string& full_path) const {
    return truncated_ ? kept_ + "\n… (the summary continues in " + full_path + ")\n" : kept_;
  }

 private:
  static constexpr std::size_t kKept = std::size_t{256} << 10;
  std::FILE* f_;
  std::string kept_;
  bool truncated_ = false;
};

std::string seeds_text(const FailureRow& f) {
  std::string s;
  for (int k : f.seeds) {
    char buf[24];
    std::snprintf(buf, sizeof buf, "s%03d", k);
    s += (s.empty() ? "" : ", ") + std::string(buf);
  }
  if (f.runs > static_cast<long>(f.seeds.size())) s += ", …";
  return std::to_string(f.runs) + " (" + s + ")";
}

void markdown(MdOut& md, const SweepSpec& spec, const Engine& e, long complete) {
  const long expected = run_count(spec);
  const int ref_c = reference_controller(spec);
  const std::string ref = spec.controllers[ref_c].label;
  const bool has_grid = grid_size(spec) > 1;
  const std::string gref = grid_label(spec, spec.grid_reference);
  md << "# Sweep `" + spec.name + "`\n\n";
  md << std::to_string(complete) + " of " + std::to_string(expected) +
            " runs complete; RMSE of ||p - p_d|| over each run's steady-state window, mean ± 95% "
            "confidence half-width (Student t) over seeds; empty cells: no successful seed "
            "(\"all\" in the failed column) or, for the spread, only one.\n\n";
  if (spec.controllers.size() > 1 || has_grid) {
    md << "Paired differences against the reference controller **" + ref + "**" +
              (has_grid ? " and the reference grid point **" + gref + "**" : std::string()) +
              " (`paired.reference`" + (has_grid ? ", `paired.grid_reference`" : "") +
              "; the default controller is DOB-IBS when the sweep has it, else the first "
              "listed).\n\n";
  }
  const bool paper = !spec.paper_rmse.empty();
  md << std::string(
            "| scenario | grid point | controller | n | failed | RMSE mean [m] | ± 95% CI [m] "
            "| std [m] | rotor saturation |") +
            (paper ? " paper Table 1 [m] |" : "") + "\n";
  md << std::string("|---|---|---|---|---|---|---|---|---|") + (paper ? "---|" : "") + "\n";
  const auto& stats = e.stats();
  for (std::size_t i = 0; i < stats.size(); ++i) {
    if (i % 4096 == 0) check_interrupt("writing the sweep's summaries");
    const Aggregate a = e.aggregate(i);
    // No successful seed: the statistics cells stay empty, and the failed count says "all".
    const std::string failed = (a.n == 0 && a.failed > 0 ? "all " : "") + std::to_string(a.failed);
    std::string row = "| " + a.scenario + " | " + a.grid + " | " + a.controller + " | " +
                      std::to_string(a.n) + " | " + failed + " | " + md_cell(a.mean, "%.5f") +
                      " | " + md_cell(a.ci95, "%.5f") + " | " + md_cell(a.stddev, "%.5f") + " | " +
                      md_cell(a.saturation_mean, "%.3f") + " |";
    if (paper) {
      auto it = spec.paper_rmse.find(a.controller);
      row += ' ';
      if (it != spec.paper_rmse.end()) row += md_cell(it->second, "%.6g");
      row += " |";
    }
    md << row + "\n";
  }
  // A paired table: the compared rows; comparisons without a single pair are grouped below it.
  auto paired_table = [&](bool by_controller) {
    long finite_p = 0;
    for (const auto& st : stats)
      finite_p += !std::isnan(by_controller ? st.ref_diff_p : st.grid_diff_p);
    const bool holm = finite_p > 1;
    md << std::string(
              by_controller
                  ? "| scenario | grid point | difference | pairs | mean [m] | ± 95% CI [m] | p |"
                  : "| scenario | controller | grid point | pairs | mean [m] | ± 95% CI [m] | p "
                    "|") +
              (holm ? " p (Holm) |" : "") + "\n|---|---|---|---|---|---|---|" +
              (holm ? "---|" : "") + "\n";
    std::map<std::string, std::vector<std::string>> unpaired;  // where -> which
    long unpaired_count = 0;
    for (std::size_t i = 0; i < stats.size(); ++i) {
      const Aggregate a = e.aggregate(i);
      const bool skip = by_controller ? a.controller == ref : a.grid_index == spec.grid_reference;
      if (skip) continue;
      const long pairs = by_controller ? a.ref_pairs : a.grid_pairs;
      const std::string what = by_controller ? a.controller + " − " + ref : a.grid;
      if (pairs == 0) {
        ++unpaired_count;
        const std::string where =
            by_controller ? a.scenario + " at " + a.grid : a.scenario + ", " + a.controller;
        auto& list = unpaired[where];
        if (list.size() < 8) list.push_back(by_controller ? a.controller : a.grid);
        continue;
      }
      const double mean = by_controller ? a.ref_diff_mean : a.grid_diff_mean;
      const double ci = by_controller ? a.ref_diff_ci95 : a.grid_diff_ci95;
      const double p = by_controller ? a.ref_diff_p : a.grid_diff_p;
      const double ph = by_controller ? a.ref_diff_p_holm : a.grid_diff_p_holm;
      std::string row = "| " + a.scenario + " | " + (by_controller ? a.grid : a.controller) +
                        " | " + what + " | " + std::to_string(pairs) + " | " +
                        md_cell(mean, "%+.5f") + " | " + md_cell(ci, "%.5f") + " | " +
                        md_cell(p, "%.3g") + " |";
      if (holm) row.append(" ").append(md_cell(ph, "%.3g")).append(" |");
      row += '\n';
      md << row;
    }
    if (unpaired_count > 0) {
      md << "\nNot compared, no seed where both runs succeeded (" + std::to_string(unpaired_count) +
                " comparison" + (unpaired_count > 1 ? "s" : "") + "): ";
      std::size_t shown = 0;
      for (const auto& [where, list] : unpaired) {
        if (shown++ == 20) {
          md << "; …";
          break;
        }
        std::string l;
        for (const auto& w : list) l += (l.empty() ? "" : ", ") + w;
        md << std::string(shown > 1 ? "; " : "") + where + ": " + l;
      }
      md << ".\n";
    }
  };
  if (spec.controllers.size() > 1) {
    md << "\n## Paired differences against " + ref + " (reference controller)\n\n" +
              "RMSE of each controller minus " + ref +
              "'s on the same seed index (same wind and noise), over the seeds where both "
              "succeeded; mean ± 95% confidence half-width (Student t), the two-sided paired "
              "t-test p-value and, with more than one comparison, Holm's adjusted p-value over "
              "all of them.\n\n";
    paired_table(true);
  }
  if (has_grid) {
    md << "\n## Paired differences against grid point " + gref + " (reference grid point)\n\n" +
              "RMSE at each grid point minus the same controller's at " + gref +
              " on the same seed index.\n\n";
    paired_table(false);
  }
  long failed_runs = e.failures_not_listed();
  for (const auto& [k, f] : e.failures()) failed_runs += f.runs;
  if (failed_runs > 0) {
    md << "\n## Failed runs (" + std::to_string(failed_runs) + ")\n\n" +
              "| scenario | grid point | controller | status | reason | runs (seeds) | t_end [s] "
              "|\n"
              "|---|---|---|---|---|---|---|\n";
    for (const auto& [key, f] : e.failures()) {
      const Aggregate a = e.aggregate(static_cast<std::size_t>(std::get<0>(key)));
      char t[64];
      if (f.t_min == f.t_max)
        std::snprintf(t, sizeof t, "%.3f", f.t_min);
      else
        std::snprintf(t, sizeof t, "%.3f–%.3f", f.t_min, f.t_max);
      md << "| " + a.scenario + " | " + a.grid + " | " + a.controller + " | " + std::get<1>(key) +
                " | " + std::get<2>(key) + " | " + seeds_text(f) + " | " + t + " |\n";
    }
    if (e.failures_not_listed() > 0)
      md << "\n… and " + std::to_string(e.failures_not_listed()) +
                " more failed runs (runs.csv lists every run).\n";
  }
  if (complete < expected)
    md << "\n" + std::to_string(expected - complete) + " runs are missing.\n";
}

/// The summary files of a directory, each complete in its temporary file before any is renamed.
struct SummarySet {
  explicit SummarySet(const std::string& dir)
      : runs_csv((fs::path(dir) / "runs.csv").string()),
        summary_csv((fs::path(dir) / "summary.csv").string()),
        summary_md((fs::path(dir) / "summary.md").string()),
        summary_h5((fs::path(dir) / "summary.h5").string()) {}
  void publish() {
    for (AtomicFile* f : {&runs_csv, &summary_csv, &summary_md}) f->close();
    // summary.h5 was written by write_h5_into. The renames come last, together.
    for (AtomicFile* f : {&runs_csv, &summary_csv, &summary_md, &summary_h5}) f->publish();
  }
  AtomicFile runs_csv, summary_csv, summary_md, summary_h5;
};

std::string write_all(const std::string& dir, const SweepSpec& spec, const RecordLookup& records,
                      long complete, std::size_t status_width, std::size_t reason_width) {
  // One writer of the set at a time (an unsharded sweep and a merge of the same directory).
  sweeplock::LockFile lock((fs::path(dir) / "sweep.lock").string());
  lock.lock(sweeplock::Range::kSummary, true, true);
  SummarySet files(dir);
  const auto& cols = records::run_columns();
  const auto grid_cols = grid_columns(spec);
  const std::size_t after_label = 5;  // index, id, scenario, grid, grid_label
  // The runs table's columns: the run columns with the grid values after grid_label.
  struct Col {
    const records::RunColumn* run = nullptr;
    const GridColumn* grid = nullptr;
  };
  std::vector<Col> layout;
  for (std::size_t k = 0; k < cols.size(); ++k) {
    layout.push_back({&cols[k], nullptr});
    if (k + 1 == after_label)
      for (const auto& g : grid_cols) layout.push_back({nullptr, &g});
  }
  std::size_t id_width = 1, scenario_width = 1, controller_width = 1;
  for (const auto& sc : spec.scenarios) scenario_width = std::max(scenario_width, sc.name.size());
  for (const auto& c : spec.controllers) {
    controller_width = std::max(controller_width, c.label.size());
    id_width = std::max(
        id_width, scenario_width + 3 + std::max<std::size_t>(3, digits(grid_size(spec) - 1)) + 1 +
                      c.name.size() + 2 + std::max<std::size_t>(3, digits(spec.seeds - 1)));
  }
  auto width_of = [&](const std::string& name) -> std::size_t {
    if (name == "id") return id_width;
    if (name == "scenario") return scenario_width;
    if (name == "grid_label") return grid_label_width(spec);
    if (name == "controller") return controller_width;
    if (name == "seed") return 20;
    if (name == "status") return std::max<std::size_t>(status_width, 1);
    if (name == "reason") return std::max<std::size_t>(reason_width, 1);
    return 1;
  };
  std::vector<TableColumn> run_table;
  std::string header;
  for (const auto& c : layout) {
    TableColumn t;
    if (c.run) {
      t = {c.run->name, c.run->unit, c.run->is_string,
           c.run->is_string ? width_of(c.run->name) : 1};
    } else {
      t = {c.grid->name, "", c.grid->is_string, c.grid->width};
    }
    if (!header.empty()) header += ',';
    header += csv_str(t.name);
    run_table.push_back(t);
  }
  std::FILE* runs_csv = files.runs_csv.stream();
  std::fputs((header + "\n").c_str(), runs_csv);

  Engine engine(spec, records);
  std::string md_text;
  h5::write_h5_into(files.summary_h5, [&](hid_t root) {
    write_summary_attributes(
        root, {{"sweep", spec.name},
               {"sweep_yaml", spec.text},
               {"code_version", version_string()},
               {"paired_reference", spec.controllers[reference_controller(spec)].label},
               {"grid_reference", grid_label(spec, spec.grid_reference)}});
    H5TableStream runs(root, "runs", run_table);
    std::string line;
    engine.run([&](const RunRecord& r) {
      line.clear();
      const auto idx = grid_indices(spec, r.spec.grid);
      for (std::size_t k = 0; k < layout.size(); ++k) {
        if (k) line += ',';
        if (const GridColumn* g = layout[k].grid) {
          if (g->is_string) {
            line += csv_str(g->texts[idx[g->axis]]);
            runs.set(k, g->texts[idx[g->axis]]);
          } else {
            line += g->texts[idx[g->axis]];
            runs.set(k, g->numbers[idx[g->axis]]);
          }
          continue;
        }
        const records::RunColumn& c = *layout[k].run;
        if (c.text) {
          const std::string t = c.text(r, spec);
          line += csv_str(t);
          if (c.is_string) {
            runs.set(k, t);
          } else {
            double v = 0.0;  // an index or count as text: its number
            std::from_chars(t.data(), t.data() + t.size(), v);
            runs.set(k, v);
          }
        } else {
          const double v = c.number(r);
          line += records::fmt17(v);
          runs.set(k, v);
        }
      }
      line += '\n';
      std::fwrite(line.data(), 1, line.size(), runs_csv);
      runs.end_row();
    });
    runs.finish();

    // summary.csv and /aggregates.
    std::vector<TableColumn> agg_table = {{"scenario", "", true, scenario_width},
                                          {"grid", "", false, 1},
                                          {"grid_label", "", true, grid_label_width(spec)}};
    for (const auto& g : grid_cols) agg_table.push_back({g.name, "", g.is_string, g.width});
    agg_table.push_back({"controller", "", true, controller_width});
    for (const auto& af : aggregate_fields())
      agg_table.push_back({af.field.name, af.field.unit, false, 1});
    std::string agg_header;
    for (const auto& t : agg_table) {
      if (!agg_header.empty()) agg_header += ',';
      agg_header += csv_str(t.name);
    }
    std::FILE* summary_csv = files.summary_csv.stream();
    std::fputs((agg_header + "\n").c_str(), summary_csv);
    H5TableStream aggs(root, "aggregates", agg_table);
    for (std::size_t i = 0; i < engine.stats().size(); ++i) {
      if (i % 4096 == 0) check_interrupt("writing the sweep's summaries");
      const Aggregate a = engine.aggregate(i);
      const auto idx = grid_indices(spec, a.grid_index);
      line = csv_str(a.scenario) + "," + std::to_string(a.grid_index) + "," + csv_str(a.grid);
      std::size_t k = 0;
      aggs.set(k++, a.scenario);
      aggs.set(k++, static_cast<double>(a.grid_index));
      aggs.set(k++, a.grid);
      for (const auto& g : grid_cols) {
        if (g.is_string) {
          line += ',';
          line += csv_str(g.texts[idx[g.axis]]);
          aggs.set(k++, g.texts[idx[g.axis]]);
        } else {
          line += ',';
          line += g.texts[idx[g.axis]];
          aggs.set(k++, g.numbers[idx[g.axis]]);
        }
      }
      line += ',';
      line += a.controller;
      aggs.set(k++, a.controller);
      for (const auto& af : aggregate_fields()) {
        const double v = af.field.get(a);
        line += ',';
        if (af.field.kind == Field<Aggregate>::Kind::kCount)
          line += std::to_string(static_cast<long>(v));
        else
          line += records::fmt17(v);
        aggs.set(k++, v);
      }
      line += '\n';
      std::fwrite(line.data(), 1, line.size(), summary_csv);
      aggs.end_row();
    }
    aggs.finish();
  });
  MdOut md(files.summary_md.stream());
  markdown(md, spec, engine, complete);
  md_text = md.text((fs::path(dir) / "summary.md").string());
  files.publish();
  return md_text;
}

}  // namespace

std::vector<Aggregate> aggregate(const SweepSpec& spec, const RecordLookup& records) {
  Engine e(spec, records);
  e.run([](const RunRecord&) {});
  std::vector<Aggregate> out;
  for (std::size_t i = 0; i < e.stats().size(); ++i) out.push_back(e.aggregate(i));
  return out;
}

std::vector<Aggregate> aggregate(const SweepSpec& spec, const std::map<long, RunRecord>& runs) {
  return aggregate(spec, lookup(runs));
}

std::string write_summaries(const std::string& dir, const SweepSpec& spec,
                            const RecordSet& records) {
  return write_all(dir, spec, lookup(records), records.size(), records.status_width(),
                   records.reason_width());
}

std::string write_summaries(const std::string& dir, const SweepSpec& spec,
                            const std::map<long, RunRecord>& runs) {
  std::size_t sw = 0, rw = 0;
  for (const auto& [i, r] : runs) {
    sw = std::max(sw, r.status.size());
    rw = std::max(rw, r.reason.size());
  }
  return write_all(dir, spec, lookup(runs), static_cast<long>(runs.size()), sw, rw);
}

}  // namespace dobibs
