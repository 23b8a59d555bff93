#include "records.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

#include "dobibs/core/random.hpp"
#include "dobibs/core/version.hpp"
#include "dobibs/io/record_schema.hpp"
#include "dobibs/io/trace_reader.hpp"

namespace dobibs {
namespace records {

namespace fs = std::filesystem;

std::string fmt17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

namespace {

std::string hex(std::uint64_t v) {
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

/// A numeric field of a whole record: the run-level ones, then a schema field of a part.
struct RecordField {
  const char* name;
  const char* unit;
  bool is_count;
  std::function<double(const RunRecord&)> get;
  std::function<void(RunRecord&, double)> set;
};

template <class T>
void add_part(std::vector<RecordField>& out, std::span<const Field<T>> fields, T RunRecord::*part) {
  for (const auto& f : fields) {
    if (!f.tabled) continue;
    out.push_back({f.name, f.unit, f.kind == Field<T>::Kind::kCount,
                   [part, get = f.get](const RunRecord& r) { return get(r.*part); },
                   [part, set = f.set](RunRecord& r, double v) { set(r.*part, v); }});
  }
}

/// Numeric fields in record and runs.csv order.
const std::vector<RecordField>& record_fields() {
  static const std::vector<RecordField> fields = [] {
    std::vector<RecordField> out;
    out.push_back({"t_end", "s", false, [](const RunRecord& r) { return r.t_end; },
                   [](RunRecord& r, double v) { r.t_end = v; }});
    add_part(out, metric_fields(), &RunRecord::metrics);
    add_part(out, solver_fields(), &RunRecord::stats);
    out.push_back({"ticks", "", true,
                   [](const RunRecord& r) { return static_cast<double>(r.ticks); },
                   [](RunRecord& r, double v) { r.ticks = static_cast<long>(v); }});
    return out;
  }();
  return fields;
}

}  // namespace

std::string record_path(const std::string& dir, const RunSpec& r) {
  return (fs::path(dir) / "runs" / (r.id + ".run")).string();
}

namespace {
/// FNV-1a of a wind CSV's samples (t, then w in N, as their bytes).
std::uint64_t series_digest(const WindSeries& series) {
  std::string bytes;
  bytes.reserve(series.t.size() * 4 * sizeof(double));
  auto put = [&bytes](double v) { bytes.append(reinterpret_cast<const char*>(&v), sizeof v); };
  for (std::size_t i = 0; i < series.t.size(); ++i) {
    put(series.t[i]);
    for (int k = 0; k < 3; ++k) put(series.w[i][k]);
  }
  return fnv1a(bytes);
}
/// FNV-1a of a reference CSV's samples (t, p, yaw, then the derivative columns, as their bytes).
std::uint64_t path_digest(const SampledPath& path) {
  std::string bytes;
  auto put = [&bytes](double v) { bytes.append(reinterpret_cast<const char*>(&v), sizeof v); };
  for (std::size_t i = 0; i < path.t.size(); ++i) {
    put(path.t[i]);
    for (int k = 0; k < 3; ++k) put(path.p[i][k]);
  }
  for (double y : path.yaw) put(y);
  for (const auto& column : path.derivatives)
    for (const Vec3& d : column)
      for (int k = 0; k < 3; ++k) put(d[k]);
  return fnv1a(bytes);
}
}  // namespace

std::uint64_t config_hash(const Scenario& s) {
  Scenario t = s;
  t.seed = 0;
  std::uint64_t h = fnv1a(dump_scenario(t));
  // The dump names a wind CSV by its path only: its samples are part of what the run flew, so an
  // edited file does not pass for the one a completed run read.
  if (s.wind.model == WindParams::Model::kCsv)
    h = derive_seed(h, series_digest(s.wind.csv().series));
  if (const auto* c = std::get_if<CsvReferenceParams>(&s.trajectory))
    h = derive_seed(h, path_digest(c->path_data));
  return derive_seed(h, s.seed);
}

namespace {
/// The checksum line's value: FNV-1a 64 (core/random.hpp) of the record's text before it.
std::string checksum_of(std::string_view body) { return hex(fnv1a(body)); }

/// A number field: the whole text must parse ("nan"/"inf" included: a failed run's metrics).
bool parse_number(const std::string& t, bool is_count, double& out) {
  if (t.empty()) return false;
  char* end = nullptr;
  errno = 0;
  if (is_count) {
    const long v = std::strtol(t.c_str(), &end, 10);
    out = static_cast<double>(v);
  } else {
    out = std::strtod(t.c_str(), &end);
  }
  return *end == '\0' && errno != ERANGE;
}
}  // namespace

std::string serialise(const RunRecord& r, std::uint64_t config_hash) {
  std::ostringstream o;
  o << "id " << r.spec.id << "\n"
    << "index " << r.spec.index << "\n"
    << "seed " << r.spec.seed << "\n"
    << "config_hash " << hex(config_hash) << "\n"
    << "code_version " << version_string() << "\n"
    << "status " << r.status << "\n"
    << "reason " << r.reason << "\n";
  for (const auto& f : record_fields()) {
    const double v = f.get(r);
    o << f.name << " ";
    if (f.is_count)
      o << static_cast<long>(v);
    else
      o << fmt17(v);
    o << "\n";
  }
  std::string body = o.str();
  body += "checksum " + checksum_of(body) + "\nend\n";
  return body;
}

Parsed deserialise(const std::string& text, const RunSpec& spec, std::uint64_t config_hash) {
  auto bad = [](std::string why) { return Parsed{std::nullopt, std::move(why)}; };
  if (text.empty()) return bad("empty file");
  // The last two lines are "checksum <hex>" and "end"; the checksum covers all before them.
  const std::string tail_end = "\nend\n";
  if (text.size() < tail_end.size() ||
      text.compare(text.size() - tail_end.size(), tail_end.size(), tail_end) != 0)
    return bad("incomplete (no final 'end' line)");
  const std::string body_and_sum = text.substr(0, text.size() - tail_end.size() + 1);
  const auto sum_at = body_and_sum.rfind("checksum ");
  if (sum_at == std::string::npos || (sum_at > 0 && body_and_sum[sum_at - 1] != '\n'))
    return bad("no checksum line (written by an older version, or damaged)");
  const std::string body = body_and_sum.substr(0, sum_at);
  const std::string sum = body_and_sum.substr(sum_at + 9, body_and_sum.size() - sum_at - 10);
  if (sum != checksum_of(body)) return bad("checksum mismatch (edited or damaged)");
  std::map<std::string, std::string> kv;
  std::istringstream in(body);
  for (std::string line; std::getline(in, line);) {
    const auto sp = line.find(' ');
    if (sp == std::string::npos || !kv.emplace(line.substr(0, sp), line.substr(sp + 1)).second)
      return bad("malformed line '" + line.substr(0, 60) + "'");
  }
  auto has = [&](const char* k) { return kv.count(k) != 0; };
  if (kv["id"] != spec.id) return bad("the record of another run (" + kv["id"].substr(0, 80) + ")");
  if (kv["index"] != std::to_string(spec.index) || kv["seed"] != std::to_string(spec.seed))
    return bad("index or seed differ from this sweep's run " + spec.id);
  if (kv["config_hash"] != hex(config_hash))
    return bad(
        "made with another configuration (the resolved scenario, the wind CSV's samples or the "
        "seed changed)");
  if (kv["code_version"] != version_string())
    return bad("made by another code version (" + kv["code_version"].substr(0, 60) + ", this is " +
               version_string() + ")");
  if (!has("status") || !has("reason")) return bad("no status or reason");
  RunRecord r;
  r.spec = spec;
  r.status = kv["status"];
  r.reason = kv["reason"];
  for (const auto& f : record_fields()) {
    double v = 0.0;
    if (!has(f.name) || !parse_number(kv[f.name], f.is_count, v))
      return bad(std::string("field ") + f.name + " missing or not a number");
    f.set(r, v);
  }
  return {r, {}};
}

const std::vector<RunColumn>& run_columns() {
  static const std::vector<RunColumn> columns = [] {
    using R = const RunRecord&;
    using S = const SweepSpec&;
    auto label = [](const char* name, bool is_string, auto text) {
      RunColumn c;
      c.name = name;
      c.is_string = is_string;
      c.text = text;
      return c;
    };
    std::vector<RunColumn> out = {
        label("index", false, [](R r, S) { return std::to_string(r.spec.index); }),
        label("id", true, [](R r, S) { return r.spec.id; }),
        label("scenario", true, [](R r, S s) { return s.scenarios[r.spec.scenario].name; }),
        label("grid", false, [](R r, S) { return std::to_string(r.spec.grid); }),
        label("grid_label", true, [](R r, S s) { return grid_label(s, r.spec.grid); }),
        label("controller", true,
              [](R r, S) { return std::string(display_name(r.spec.controller)); }),
        label("seed_index", false, [](R r, S) { return std::to_string(r.spec.seed_index); }),
        // A string in summary.h5: a uint64 seed is not exact as a float64.
        label("seed", true, [](R r, S) { return std::to_string(r.spec.seed); }),
        label("status", true, [](R r, S) { return r.status; }),
        label("reason", true, [](R r, S) { return r.reason; }),
    };
    for (const auto& f : record_fields()) {
      RunColumn c;
      c.name = f.name;
      c.unit = f.unit;
      c.is_count = f.is_count;
      c.number = f.get;
      out.push_back(c);
    }
    return out;
  }();
  return columns;
}

}  // namespace records

namespace fs = std::filesystem;

namespace {
/// The file's bytes; nullopt when it does not exist (or is not a regular file).
std::optional<std::string> read_text(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::string();
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

std::string trace_path(const std::string& dir, const RunSpec& r) {
  return (fs::path(dir) / "traces" / (r.id + ".h5")).string();
}

std::map<long, RunRecord> read_run_records(const std::vector<std::string>& dirs,
                                           const SweepSpec& spec,
                                           std::vector<RejectedRun>* rejected) {
  std::map<long, RunRecord> out;
  // Resolving is the slow part (a YAML round trip): once per (scenario, grid point, controller).
  std::map<std::tuple<int, int, int>, Scenario> resolved;
  for (const auto& run : expand(spec)) {
    std::vector<std::string> problems;
    for (const auto& d : dirs) {
      const std::string path = records::record_path(d, run);
      const auto text = read_text(path);
      if (!text) continue;
      const auto key = std::make_tuple(run.scenario, run.grid, static_cast<int>(run.controller));
      auto it = resolved.find(key);
      if (it == resolved.end()) it = resolved.emplace(key, resolve_run(spec, run)).first;
      Scenario s = it->second;
      s.seed = run.seed;
      auto parsed = records::deserialise(*text, run, records::config_hash(s));
      if (parsed.record && run.trace) {
        // The record is written after the trace and vouches for it: check it is still there.
        const std::string tp = trace_path(d, run);
        const std::string why = trace_mismatch(
            tp, {dump_scenario(s), s.seed, parsed.record->status, parsed.record->t_end});
        if (!why.empty()) parsed = {std::nullopt, "its trace " + tp + ": " + why};
      }
      if (parsed.record) {
        out[run.index] = *parsed.record;
        problems.clear();
        break;
      }
      problems.push_back(path + ": " + parsed.problem);
    }
    if (rejected)
      for (auto& p : problems) rejected->push_back({run.index, run.id, std::move(p)});
  }
  return out;
}

}  // namespace dobibs
