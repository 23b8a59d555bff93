#include "records.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>
#include <unordered_map>

#include "dobibs/core/interrupt.hpp"
#include "dobibs/core/random.hpp"
#include "dobibs/core/version.hpp"
#include "dobibs/io/record_schema.hpp"
#include "dobibs/io/trace_reader.hpp"
#include "journal.hpp"

namespace dobibs {
namespace records {

namespace fs = std::filesystem;

std::string fmt17(double v) {
  // std::to_chars in general format with precision 17 is specified as printf's "%.17g" in the
  // C locale (the same text, "nan"/"-nan" and "inf" included), at a fraction of its cost.
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 17);
  return std::string(buf, r.ptr);
}

std::string hex16(std::uint64_t v) {
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

namespace {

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

/// The identity and outcome fields before the numeric ones.
constexpr std::size_t kLeadFields = 6;  // index, id, seed, config_hash, status, reason

/// A number field: the whole text must parse ("nan"/"-nan"/"inf" included: a failed run's
/// metrics; std::from_chars gives the same doubles as strtod, NaN sign and payload included).
bool parse_number(const std::string& t, bool is_count, double& out) {
  if (t.empty()) return false;
  const char* end = t.data() + t.size();
  if (is_count) {
    long v = 0;
    const auto r = std::from_chars(t.data(), end, v);
    out = static_cast<double>(v);
    return r.ec == std::errc() && r.ptr == end;
  }
  const auto r = std::from_chars(t.data(), end, out);
  return r.ec == std::errc() && r.ptr == end;
}

}  // namespace

const std::vector<std::string>& field_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out = {"index", "id", "seed", "config_hash", "status", "reason"};
    for (const auto& f : record_fields()) out.emplace_back(f.name);
    return out;
  }();
  return names;
}

std::string encode(const RunRecord& r, std::uint64_t config_hash) {
  std::vector<std::string> f;
  f.reserve(field_names().size());
  f.push_back(std::to_string(r.spec.index));
  f.push_back(r.spec.id);
  f.push_back(std::to_string(r.spec.seed));
  f.push_back(hex16(config_hash));
  f.push_back(r.status);
  f.push_back(r.reason);
  for (const auto& rf : record_fields()) {
    const double v = rf.get(r);
    f.push_back(rf.is_count ? std::to_string(static_cast<long>(v)) : fmt17(v));
  }
  return journal::encode('R', f);
}

Parsed decode(const std::vector<std::string>& f, const SweepSpec& spec) {
  Parsed p;
  auto bad = [&p](std::string why) {
    p.problem = std::move(why);
    return p;
  };
  if (f.size() != field_names().size())
    return bad("expected " + std::to_string(field_names().size()) + " fields, got " +
               std::to_string(f.size()));
  const auto index = parse_decimal_uint64(f[0]);
  const long n = run_count(spec);
  if (!index || *index >= static_cast<std::uint64_t>(n))
    return bad("names no run of this sweep (index '" + f[0].substr(0, 40) + "', the sweep has " +
               std::to_string(n) + " runs)");
  p.index = static_cast<long>(*index);
  const RunSpec run = run_at(spec, p.index);
  if (f[1] != run.id) return bad("the record of another run (" + f[1].substr(0, 80) + ")");
  if (f[2] != std::to_string(run.seed))
    return bad("index or seed differ from this sweep's run " + run.id);
  if (f[3] != hex16(run_config_hash(spec, run)))
    return bad(
        "made with another configuration (the resolved scenario, the wind CSV's samples or the "
        "seed changed)");
  RunRecord r;
  r.spec = run;
  r.status = f[4];
  r.reason = f[5];
  if (r.status.empty()) return bad("no status");
  const auto& fields = record_fields();
  for (std::size_t k = 0; k < fields.size(); ++k) {
    double v = 0.0;
    if (!parse_number(f[kLeadFields + k], fields[k].is_count, v))
      return bad(std::string("field ") + fields[k].name + " is not a number");
    fields[k].set(r, v);
  }
  p.record = std::move(r);
  return p;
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
              [](R r, S s) { return s.controllers[r.spec.controller_index].label; }),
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

std::string trace_path(const std::string& dir, const RunSpec& r) {
  return (fs::path(dir) / "traces" / (r.id + ".h5")).string();
}

namespace {

constexpr std::uint64_t kNoRecord = ~std::uint64_t{0};

/// The run a damaged record line most likely was (its index and id fields still agree), to
/// name it in the message and re-run it; -1 when they do not.
long damaged_run(std::string_view line, const SweepSpec& spec) {
  if (line.rfind("R\t", 0) != 0) return -1;
  const auto a = line.find('\t', 2);
  if (a == std::string_view::npos) return -1;
  const auto b = line.find('\t', a + 1);
  const auto index = parse_decimal_uint64(std::string(line.substr(2, a - 2)));
  if (!index || *index >= static_cast<std::uint64_t>(run_count(spec))) return -1;
  const std::string_view id =
      line.substr(a + 1, b == std::string_view::npos ? std::string_view::npos : b - a - 1);
  return run_at(spec, static_cast<long>(*index)).id == id ? static_cast<long>(*index) : -1;
}
constexpr int kOffsetBits = 40;  // a journal of up to 1 TiB; up to 2^24 journal files

}  // namespace

struct RecordSet::Impl {
  const SweepSpec* spec = nullptr;
  std::vector<std::string> files;
  std::vector<std::uint64_t> where;  // per run: (file << 40) | offset, or kNoRecord
  // Open journals for get() (a few at a time).
  mutable std::unordered_map<std::uint32_t, int> fds;
  mutable std::string buf;
  mutable std::vector<std::string> fields;  // get()'s decoded line

  ~Impl() {
    for (const auto& [k, fd] : fds) ::close(fd);
  }
  int fd_of(std::uint32_t file) const {
    if (auto it = fds.find(file); it != fds.end()) return it->second;
    if (fds.size() >= 64) {
      for (const auto& [k, fd] : fds) ::close(fd);
      fds.clear();
    }
    const int fd = ::open(files[file].c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
    if (fd < 0) throw ConfigError(files[file] + ": cannot be read again: " + std::strerror(errno));
    fds[file] = fd;
    return fd;
  }
  /// The line at `offset` of journal `file` (without its LF).
  std::string_view line_at(std::uint32_t file, std::uint64_t offset) const {
    const int fd = fd_of(file);
    buf.clear();
    char piece[4096];
    while (true) {
      const ssize_t n = ::pread(fd, piece, sizeof piece, static_cast<off_t>(offset + buf.size()));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0)
        throw ConfigError(files[file] + ": changed while it was read (a record at byte " +
                          std::to_string(offset) + " is gone)");
      const char* nl = static_cast<const char*>(std::memchr(piece, '\n', static_cast<size_t>(n)));
      buf.append(piece, nl ? static_cast<size_t>(nl - piece) : static_cast<size_t>(n));
      if (nl) return buf;
    }
  }
};

RecordSet::RecordSet(const std::vector<std::string>& dirs, const SweepSpec& spec,
                     const std::function<void(const RejectedRun&)>& rejected)
    : impl_(std::make_unique<Impl>()) {
  impl_->spec = &spec;
  const long n = run_count(spec);
  impl_->where.assign(static_cast<std::size_t>(n), kNoRecord);
  const std::string version = version_string();
  // Problems are kept until the end: a run with an invalid entry in one journal and a valid one
  // in another is done, and its invalid entry is not reported.
  struct Problem {
    long index;
    std::uint32_t file;
    long line;
    std::uint32_t text;
  };
  std::vector<Problem> problems;
  std::vector<std::string> texts;
  std::map<std::string, std::uint32_t> text_ids;
  auto note = [&](long index, std::uint32_t file, long line, const std::string& why) {
    auto [it, fresh] = text_ids.emplace(why, static_cast<std::uint32_t>(texts.size()));
    if (fresh) texts.push_back(why);
    problems.push_back({index, file, line, it->second});
  };
  // The resolved scenario of the last traced group (a trace is checked against its dump).
  long traced_group = -1;
  Scenario traced;
  std::vector<std::string> fields;
  for (const auto& d : dirs) {
    check_layout(d);
    for (const auto& file : journal::files(d)) {
      const auto file_no = static_cast<std::uint32_t>(impl_->files.size());
      if (file_no >= (1u << 24)) throw ConfigError(d + ": more than 2^24 journal files");
      impl_->files.push_back(file);
      bool session_ok = false;
      std::string session_problem = "no session header before it";
      journal::scan(
          file,
          [&](const journal::ScannedLine& l) {
            if (l.line_number % 4096 == 0) check_interrupt("reading the sweep's journals");
            if (!l.complete) {
              ++torn_;  // the entry a killed process was appending
              return;
            }
            char kind = 0;
            std::string why;
            if (!journal::decode(l.text, kind, fields, why)) {
              note(damaged_run(l.text, spec), file_no, l.line_number, why);
              return;
            }
            if (kind == 'S') {
              journal::Session s;
              if (!journal::parse_session(fields, s, why)) {
                session_ok = false;
                session_problem = why;
              } else if (s.code_version != version) {
                session_ok = false;
                session_problem = "made by another code version (" + s.code_version.substr(0, 60) +
                                  ", this is " + version + ")";
              } else if (s.fields != records::field_names()) {
                session_ok = false;
                session_problem = "its session lists other record fields";
              } else {
                session_ok = true;
              }
              return;
            }
            if (kind != 'R') return;  // E: a session's end
            const auto idx = fields.empty() ? std::nullopt : parse_decimal_uint64(fields[0]);
            const long index = idx && *idx < static_cast<std::uint64_t>(n) ? *idx : -1;
            if (index >= 0 && impl_->where[index] != kNoRecord) return;  // first valid wins
            if (!session_ok) {
              note(index, file_no, l.line_number, session_problem);
              return;
            }
            records::Parsed p = records::decode(fields, spec);
            if (p.record && p.record->spec.trace) {
              // The record is written after the trace and vouches for it: check it is there.
              const RunSpec& run = p.record->spec;
              const long g = group_index(spec, run);
              if (g != traced_group) {
                traced = resolve_run(spec, run);
                traced_group = g;
              }
              Scenario s = traced;
              s.seed = run.seed;
              const std::string tp = trace_path(d, run);
              const std::string mismatch =
                  trace_mismatch(tp, {dump_scenario(s), s.seed, p.record->status, p.record->t_end});
              if (!mismatch.empty()) p = {std::nullopt, index, "its trace " + tp + ": " + mismatch};
            }
            if (!p.record) {
              note(p.index, file_no, l.line_number, p.problem);
              return;
            }
            impl_->where[p.index] = (std::uint64_t{file_no} << kOffsetBits) | l.offset;
            ++count_;
            failed_ += p.record->status != "ok";
            status_width_ = std::max(status_width_, p.record->status.size());
            reason_width_ = std::max(reason_width_, p.record->reason.size());
          },
          [&](const std::string& why) { note(-1, file_no, 0, why); });
    }
  }
  if (!rejected) return;
  for (const auto& p : problems) {
    if (p.index >= 0 && impl_->where[p.index] != kNoRecord) continue;
    RejectedRun r;
    r.index = p.index;
    if (p.index >= 0) r.id = run_at(spec, p.index).id;
    r.problem = impl_->files[p.file] + (p.line > 0 ? ":" + std::to_string(p.line) : "") + ": " +
                texts[p.text];
    rejected(r);
  }
}

RecordSet::~RecordSet() = default;
RecordSet::RecordSet(RecordSet&&) noexcept = default;

bool RecordSet::has(long index) const {
  return index >= 0 && index < static_cast<long>(impl_->where.size()) &&
         impl_->where[index] != kNoRecord;
}

bool RecordSet::get(long index, RunRecord& out) const {
  if (!has(index)) return false;
  const std::uint64_t w = impl_->where[index];
  const auto file = static_cast<std::uint32_t>(w >> kOffsetBits);
  const std::uint64_t offset = w & ((std::uint64_t{1} << kOffsetBits) - 1);
  const std::string_view line = impl_->line_at(file, offset);
  char kind = 0;
  std::string why;
  records::Parsed p;
  if (journal::decode(line, kind, impl_->fields, why) && kind == 'R')
    p = records::decode(impl_->fields, *impl_->spec);
  if (!p.record || p.index != index)
    throw ConfigError(impl_->files[file] + ": changed while it was read (the record at byte " +
                      std::to_string(offset) + " is no longer the one of run " +
                      std::to_string(index) + ")");
  out = std::move(*p.record);
  return true;
}

RecordLookup lookup(const RecordSet& records) {
  return [&records](long index, RunRecord& out) { return records.get(index, out); };
}

RecordLookup lookup(const std::map<long, RunRecord>& records) {
  return [&records](long index, RunRecord& out) {
    const auto it = records.find(index);
    if (it == records.end()) return false;
    out = it->second;
    return true;
  };
}

std::map<long, RunRecord> read_run_records(const std::vector<std::string>& dirs,
                                           const SweepSpec& spec,
                                           std::vector<RejectedRun>* rejected) {
  const RecordSet set(dirs, spec, [&](const RejectedRun& r) {
    if (rejected) rejected->push_back(r);
  });
  std::map<long, RunRecord> out;
  RunRecord r;
  for (long i = 0; i < run_count(spec); ++i)
    if (set.get(i, r)) out.emplace(i, r);
  return out;
}

}  // namespace dobibs
