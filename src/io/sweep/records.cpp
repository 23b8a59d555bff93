#include "records.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

#include "dobibs/core/random.hpp"
#include "dobibs/io/record_schema.hpp"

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
    out.push_back({"ticks", "", true, [](const RunRecord& r) { return static_cast<double>(r.ticks); },
                   [](RunRecord& r, double v) { r.ticks = static_cast<long>(v); }});
    return out;
  }();
  return fields;
}

}  // namespace

std::string record_path(const std::string& dir, const RunSpec& r) {
  return (fs::path(dir) / "runs" / (r.id + ".run")).string();
}

std::uint64_t config_hash(const Scenario& s) {
  Scenario t = s;
  t.seed = 0;
  return derive_seed(fnv1a(dump_scenario(t)), s.seed);
}

std::string serialise(const RunRecord& r, std::uint64_t config_hash) {
  std::ostringstream o;
  o << "id " << r.spec.id << "\n"
    << "index " << r.spec.index << "\n"
    << "seed " << r.spec.seed << "\n"
    << "config_hash " << hex(config_hash) << "\n"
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
  o << "end\n";
  return o.str();
}

std::optional<RunRecord> deserialise(const std::string& text, const RunSpec& spec,
                                     std::uint64_t config_hash) {
  std::map<std::string, std::string> kv;
  std::istringstream in(text);
  bool ended = false;
  for (std::string line; std::getline(in, line);) {
    if (line == "end") {
      ended = true;
      break;
    }
    const auto sp = line.find(' ');
    kv[line.substr(0, sp)] = sp == std::string::npos ? "" : line.substr(sp + 1);
  }
  if (!ended || kv["id"] != spec.id || kv["config_hash"] != hex(config_hash)) return std::nullopt;
  RunRecord r;
  r.spec = spec;
  r.status = kv["status"];
  r.reason = kv["reason"];
  for (const auto& f : record_fields()) {
    const std::string& t = kv[f.name];
    f.set(r, f.is_count ? static_cast<double>(std::strtol(t.c_str(), nullptr, 10))
                        : std::strtod(t.c_str(), nullptr));
  }
  return r;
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
        label("controller", true, [](R r, S) { return std::string(display_name(r.spec.controller)); }),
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

namespace {
std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

std::map<long, RunRecord> read_run_records(const std::vector<std::string>& dirs,
                                           const SweepSpec& spec) {
  std::map<long, RunRecord> out;
  // Resolving is the slow part (a YAML round trip): once per (scenario, grid point, controller).
  std::map<std::tuple<int, int, int>, Scenario> resolved;
  for (const auto& run : expand(spec)) {
    for (const auto& d : dirs) {
      const std::string text = read_text(records::record_path(d, run));
      if (text.empty()) continue;
      const auto key = std::make_tuple(run.scenario, run.grid, static_cast<int>(run.controller));
      auto it = resolved.find(key);
      if (it == resolved.end()) it = resolved.emplace(key, resolve_run(spec, run)).first;
      Scenario s = it->second;
      s.seed = run.seed;
      const auto h = records::config_hash(s);
      if (auto rec = records::deserialise(text, run, h)) {
        out[run.index] = *rec;
        break;
      }
    }
  }
  return out;
}

}  // namespace dobibs
