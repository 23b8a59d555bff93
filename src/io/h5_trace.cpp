// HDF5 writers (layout: docs/hdf5-layout.md): run traces and sweep summary tables, written
// atomically through io/atomic_file.
//
// Every HDF5 id lives in a move-only RAII handle, and every HDF5 return code is checked; a
// failure throws and the handles unwind in reverse order. HDF5 builds the file in memory; our own
// code writes the image to a temporary file and renames it into place. The Debian serial HDF5
// build is not thread-safe, so all HDF5 calls happen under one global mutex (sweeps write traces
// from several threads). Both file kinds share this path (write_h5_atomic) and the dataset and
// attribute helpers.
#include "dobibs/io/h5_trace.hpp"

#include <hdf5.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "dobibs/core/version.hpp"
#include "dobibs/io/record_schema.hpp"

namespace dobibs {

namespace {

namespace fs = std::filesystem;

constexpr int kFormatVersion = 1;         // dobibs-trace
constexpr int kSummaryFormatVersion = 1;  // dobibs-sweep-summary
constexpr hsize_t kChunkRows = 4096;
// Deflate level 1 after shuffle, chosen by measurement (docs/integrator-study.md, paper scenario,
// 6001 samples): 3.38 MB and 283 ms CPU per traced run against 3.35 MB and 296 ms at level 4
// and 5.61 MB and 260 ms uncompressed (untraced: 96 ms) - 1% larger files for a quarter of the
// compressor's time; higher levels buy nothing on shuffled doubles.
constexpr unsigned kDeflateLevel = 1;
// Growth step of the in-memory file image.
constexpr std::size_t kCoreIncrement = std::size_t{4} << 20;

// Serialises every HDF5 call in the process (the library build is not thread-safe).
std::mutex g_hdf5_mutex;

// An HDF5 failure, described by what the writer was doing; turned into OutputError (with the
// path) at the API boundary.
class Hdf5Failure : public std::runtime_error {
 public:
  explicit Hdf5Failure(const std::string& what) : std::runtime_error(what) {}
};

// The innermost message on the HDF5 error stack says why a call failed (e.g. "disk full");
// the API-level message only says which call.
herr_t innermost_error(unsigned n, const H5E_error2_t* err, void* out) {
  if (n == 0 && err != nullptr && err->desc != nullptr) {
    *static_cast<std::string*>(out) = err->desc;
  }
  return 0;
}

[[noreturn]] void hdf5_fail(const std::string& what) {
  std::string detail;
  // H5Ewalk2 does not clear the stack, so it still holds the failed call's errors.
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_error, &detail);
  H5Eclear2(H5E_DEFAULT);
  throw Hdf5Failure(detail.empty() ? what : what + " (HDF5: " + detail + ")");
}

void check(herr_t rc, const std::string& what) {
  if (rc < 0) hdf5_fail(what);
}

// Owns one HDF5 id and closes it with the matching H5*close function.
template <herr_t (*Close)(hid_t)>
class Handle {
 public:
  Handle(hid_t id, const std::string& what) : id_(id) {
    if (id_ < 0) hdf5_fail(what);
  }
  ~Handle() {
    // Errors here cannot be reported (we may be unwinding); close() reports them.
    if (id_ >= 0) Close(id_);
  }
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, -1)) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      if (id_ >= 0) Close(id_);
      id_ = std::exchange(o.id_, -1);
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  hid_t get() const { return id_; }
  // Close now and report failure (for the file, whose close writes its last metadata).
  void close(const std::string& what) {
    const hid_t id = std::exchange(id_, -1);
    check(Close(id), what);
  }

 private:
  hid_t id_;
};

using File = Handle<H5Fclose>;
using Group = Handle<H5Gclose>;
using Space = Handle<H5Sclose>;
using Dataset = Handle<H5Dclose>;
using PropList = Handle<H5Pclose>;
using Attribute = Handle<H5Aclose>;
using Datatype = Handle<H5Tclose>;

Space make_space(const std::vector<hsize_t>& dims, const std::string& what) {
  if (dims.empty()) return Space(H5Screate(H5S_SCALAR), what + ": scalar dataspace");
  return Space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
               what + ": dataspace");
}

// Variable-length UTF-8 C strings: no length limit (config_yaml can be long, and the data lives
// in the global heap, not the 64 KiB object header) and h5py reads them back as str.
Datatype string_type(const std::string& what) {
  Datatype t(H5Tcopy(H5T_C_S1), what + ": string type");
  check(H5Tset_size(t.get(), H5T_VARIABLE), what + ": string size");
  check(H5Tset_cset(t.get(), H5T_CSET_UTF8), what + ": string charset");
  check(H5Tset_strpad(t.get(), H5T_STR_NULLTERM), what + ": string padding");
  return t;
}

void write_attribute(hid_t obj, const std::string& name, hid_t file_type, hid_t mem_type,
                     const std::vector<hsize_t>& dims, const void* data) {
  const std::string what = "attribute " + name;
  Space space = make_space(dims, what);
  Attribute attr(H5Acreate2(obj, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                 "cannot create " + what);
  check(H5Awrite(attr.get(), mem_type, data), "cannot write " + what);
}

void attr_string(hid_t obj, const std::string& name, const std::string& value) {
  Datatype t = string_type("attribute " + name);
  const char* p = value.c_str();
  write_attribute(obj, name, t.get(), t.get(), {}, &p);
}

void attr_strings(hid_t obj, const std::string& name, const std::vector<std::string>& values) {
  Datatype t = string_type("attribute " + name);
  std::vector<const char*> ptrs;
  ptrs.reserve(values.size());
  for (const auto& v : values) ptrs.push_back(v.c_str());
  // A zero-length array is a valid (empty) simple dataspace, which h5py reads as an empty array,
  // but H5Awrite rejects a null buffer even when there is nothing to write.
  const char* none = nullptr;
  write_attribute(obj, name, t.get(), t.get(), {static_cast<hsize_t>(values.size())},
                  ptrs.empty() ? static_cast<const void*>(&none) : ptrs.data());
}

// Fixed little-endian file types keep files byte-identical across hosts.
void attr_double(hid_t obj, const std::string& name, double v) {
  write_attribute(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, &v);
}

void attr_doubles(hid_t obj, const std::string& name, const std::vector<double>& v) {
  write_attribute(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {static_cast<hsize_t>(v.size())},
                  v.data());
}

void attr_int64(hid_t obj, const std::string& name, std::int64_t v) {
  write_attribute(obj, name, H5T_STD_I64LE, H5T_NATIVE_INT64, {}, &v);
}

void attr_uint64(hid_t obj, const std::string& name, std::uint64_t v) {
  write_attribute(obj, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, {}, &v);
}

void attr_int32(hid_t obj, const std::string& name, std::int32_t v) {
  write_attribute(obj, name, H5T_STD_I32LE, H5T_NATIVE_INT32, {}, &v);
}

// Create the dataset `path` (absolute, or relative to `loc`) of shape `dims` (rows first) and write
// `data` (in `mem_type`; not read when there are no rows). Datasets with rows are chunked by
// kChunkRows rows (all columns in one chunk), shuffled and deflated; an empty dataset stays
// contiguous: a chunk must not exceed a fixed dimension of size 0. No modification time is
// stored, so equal content gives equal bytes.
Dataset write_dataset(hid_t loc, const std::string& path, hid_t file_type, hid_t mem_type,
                      const std::vector<hsize_t>& dims, const void* data) {
  const std::string what = "dataset " + path;
  const hsize_t rows = dims.at(0);
  Space space = make_space(dims, what);

  PropList dcpl(H5Pcreate(H5P_DATASET_CREATE), what + ": creation property list");
  check(H5Pset_obj_track_times(dcpl.get(), 0), what + ": time tracking");
  if (rows > 0) {
    std::vector<hsize_t> chunk = dims;
    chunk[0] = std::min(rows, kChunkRows);
    check(H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()),
          what + ": chunking");
    // Shuffle before deflate: grouping the bytes of the doubles makes them compress far better.
    check(H5Pset_shuffle(dcpl.get()), what + ": shuffle filter");
    check(H5Pset_deflate(dcpl.get(), kDeflateLevel), what + ": deflate filter");
  }
  Dataset ds(
      H5Dcreate2(loc, path.c_str(), file_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
      "cannot create " + what);
  if (rows > 0) {
    check(H5Dwrite(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
          "cannot write " + what);
  }
  return ds;
}

// A group without a stored modification time (see write_dataset).
Group create_group(hid_t loc, const std::string& name, const std::string& what) {
  PropList gcpl(H5Pcreate(H5P_GROUP_CREATE), what + ": creation property list");
  check(H5Pset_obj_track_times(gcpl.get(), 0), what + ": time tracking");
  return Group(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT),
               "cannot create " + what);
}

// One time series: `cols` == 0 means a 1-D dataset of N values, otherwise N x cols.
struct Series {
  std::string path;
  int cols;
  std::string units;
  std::string description;
  std::function<void(const TraceSample&, double*)> get;
};

void write_series(hid_t loc, const std::vector<TraceSample>& samples, const Series& s) {
  const auto width = static_cast<std::size_t>(std::max(s.cols, 1));
  std::vector<double> buf(samples.size() * width);
  for (std::size_t i = 0; i < samples.size(); ++i) s.get(samples[i], buf.data() + i * width);

  std::vector<hsize_t> dims{static_cast<hsize_t>(samples.size())};
  if (s.cols > 0) dims.push_back(static_cast<hsize_t>(s.cols));
  Dataset ds = write_dataset(loc, s.path, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, dims, buf.data());
  attr_string(ds.get(), "units", s.units);
  attr_string(ds.get(), "description", s.description);
}

// Extractors: copy a fixed-size Eigen vector (or a scalar) into one row.
template <class F>
std::function<void(const TraceSample&, double*)> vec(F f) {
  return [f](const TraceSample& s, double* row) {
    const auto& v = f(s);
    for (Eigen::Index k = 0; k < v.size(); ++k) row[k] = v[k];
  };
}

template <class F>
std::function<void(const TraceSample&, double*)> scalar(F f) {
  return [f](const TraceSample& s, double* row) { row[0] = f(s); };
}

std::vector<Series> trace_series(bool reference_derivatives,
                                 const std::vector<LogChannel>& channels) {
  std::vector<Series> out;
  auto add = [&](std::string path, int cols, std::string units, std::string description,
                 std::function<void(const TraceSample&, double*)> get) {
    out.push_back(
        {std::move(path), cols, std::move(units), std::move(description), std::move(get)});
  };
  add("/time", 0, "s", "simulation time of the sample", scalar([](auto& s) { return s.t; }));

  add("/state/position", 3, "m", "position p of the vehicle in the NED frame N [north, east, down]",
      vec([](auto& s) -> auto& { return s.p; }));
  add("/state/velocity", 3, "m/s", "velocity v = p' in N",
      vec([](auto& s) -> auto& { return s.v; }));
  add("/state/quaternion", 4, "1", "attitude quaternion [w, x, y, z] of R_NB (B to N)",
      vec([](auto& s) -> auto& { return s.q; }));
  add("/state/euler", 3, "rad", "ZYX Euler angles [roll, pitch, yaw] of R_NB",
      vec([](auto& s) -> auto& { return s.euler; }));
  add("/state/body_rate", 3, "rad/s", "angular velocity omega in the body frame B (FRD)",
      vec([](auto& s) -> auto& { return s.omega; }));

  add("/reference/position", 3, "m", "reference position p_d in N",
      vec([](auto& s) -> auto& { return s.ref.d[0]; }));
  if (reference_derivatives) {
    add("/reference/velocity", 3, "m/s", "p_d' in N",
        vec([](auto& s) -> auto& { return s.ref.d[1]; }));
    add("/reference/acceleration", 3, "m/s^2", "p_d'' in N",
        vec([](auto& s) -> auto& { return s.ref.d[2]; }));
    add("/reference/jerk", 3, "m/s^3", "p_d''' in N",
        vec([](auto& s) -> auto& { return s.ref.d[3]; }));
    add("/reference/snap", 3, "m/s^4", "p_d'''' in N",
        vec([](auto& s) -> auto& { return s.ref.d[4]; }));
  }

  add("/command/thrust", 0, "N", "controller thrust command u along -b3",
      scalar([](auto& s) { return s.command.thrust; }));
  add("/command/torque", 3, "N m", "controller torque command tau in B",
      vec([](auto& s) -> auto& { return s.command.torque; }));

  const std::string rotors = " [rotor 0 front-right, 1 rear-left, 2 front-left, 3 rear-right]";
  add("/actuators/rotor_command", 4, "N", "saturated rotor thrust commands" + rotors,
      vec([](auto& s) -> auto& { return s.plant.rotor_command; }));
  add("/actuators/rotor_thrust", 4, "N", "actual rotor thrusts" + rotors,
      vec([](auto& s) -> auto& { return s.plant.rotor_thrust; }));
  add("/actuators/thrust", 0, "N", "actual total thrust T along -b3",
      scalar([](auto& s) { return s.plant.thrust; }));
  add("/actuators/torque", 3, "N m", "actual body torque in B",
      vec([](auto& s) -> auto& { return s.plant.torque; }));

  add("/environment/wind", 3, "m/s", "wind velocity w in N",
      vec([](auto& s) -> auto& { return s.wind; }));
  add("/environment/disturbance", 3, "N", "true disturbance force d_f in N",
      vec([](auto& s) -> auto& { return s.plant.d_f; }));

  // The controller's own channels, exactly as the running law declares them.
  std::size_t offset = 0;
  for (const LogChannel& c : channels) {
    add("/controller/" + c.name, c.size == 1 ? 0 : c.size, c.unit, c.description,
        [offset, n = c.size](const TraceSample& s, double* row) {
          for (int k = 0; k < n; ++k)
            row[k] = offset + static_cast<std::size_t>(k) < s.log.size() ? s.log[offset + static_cast<std::size_t>(k)] : 0.0;
        });
    offset += static_cast<std::size_t>(c.size);
  }
  return out;
}

// One schema field (io/record_schema.hpp) as a root attribute: counts as int64, reals as float64.
template <class T>
void attr_field(hid_t root, const Field<T>& f, const T& record) {
  if (!f.trace_name) return;
  if (f.kind == Field<T>::Kind::kCount)
    attr_int64(root, f.trace_name, static_cast<std::int64_t>(f.get(record)));
  else
    attr_double(root, f.trace_name, f.get(record));
}

void write_root_attributes(hid_t root, const TraceFileInfo& info, const RunResult& r) {
  attr_string(root, "format", "dobibs-trace");
  attr_int32(root, "format_version", kFormatVersion);
  attr_string(root, "code_version", version_string());
  attr_string(root, "config_yaml", info.config_yaml);
  attr_uint64(root, "seed", info.seed);
  attr_string(root, "controller", info.controller);
  attr_string(root, "status", to_string(r.status));
  attr_string(root, "reason", r.reason);
  attr_double(root, "t_end", r.t_end);

  for (const auto& f : solver_fields()) attr_field(root, f, r.stats);
  attr_int64(root, "controller_ticks", r.controller_ticks);

  for (const auto& f : metric_fields()) attr_field(root, f, r.metrics);
  const Vec3& axis = r.metrics.rmse_axis;
  attr_doubles(root, "rmse_axis", {axis.x(), axis.y(), axis.z()});  // rmse_x, _y, _z as one
}

void write_trace_content(hid_t root, const TraceFileInfo& info, const RunResult& result,
                         const std::vector<TraceSample>& samples, bool reference_derivatives) {
  write_root_attributes(root, info, result);
  for (const char* name :
       {"state", "reference", "command", "actuators", "environment", "controller"}) {
    Group g = create_group(root, name, std::string("group /") + name);
    if (std::string(name) == "controller")
      attr_strings(g.get(), "controller_state_names", info.controller_state_names);
  }
  for (const Series& s : trace_series(reference_derivatives, result.controller_channels))
    write_series(root, samples, s);
}

// Fills a new file through its root group (paths may be absolute).
using FileContent = std::function<void(hid_t root)>;

// Build the whole file in memory (core driver, no backing store) and return its image. HDF5
// then never touches the disk: a write error (full disk, I/O error) surfaces in our own stdio
// code instead of inside H5Fclose, where HDF5 1.10 leaves the file half-closed and crashes at
// library shutdown. Call with g_hdf5_mutex held.
std::vector<char> build_image(const FileContent& content) {
  // Library-level error printing would spam stderr from worker threads; failures are reported
  // through exceptions instead.
  check(H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr), "cannot silence HDF5 error printing");

  PropList fapl(H5Pcreate(H5P_FILE_ACCESS), "file access property list");
  check(H5Pset_fapl_core(fapl.get(), kCoreIncrement, /*backing_store=*/0), "core file driver");
  // SEMI: closing the file fails if an object is still open, instead of silently deferring the
  // close; a leaked handle is then a visible error.
  check(H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_SEMI), "file close degree");
  // No modification time on the root group either (see write_dataset).
  PropList fcpl(H5Pcreate(H5P_FILE_CREATE), "file creation property list");
  check(H5Pset_obj_track_times(fcpl.get(), 0), "root group time tracking");
  // The name only identifies the in-memory file; nothing is created under it.
  File file(H5Fcreate("dobibs-output.h5", H5F_ACC_TRUNC, fcpl.get(), fapl.get()),
            "cannot create the in-memory HDF5 file");
  {
    Group root(H5Gopen2(file.get(), "/", H5P_DEFAULT), "cannot open the root group");
    content(root.get());
  }
  check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), "cannot flush the HDF5 file");
  const ssize_t size = H5Fget_file_image(file.get(), nullptr, 0);
  if (size < 0) hdf5_fail("cannot get the size of the HDF5 file image");
  std::vector<char> image(static_cast<std::size_t>(size));
  if (H5Fget_file_image(file.get(), image.data(), image.size()) != size)
    hdf5_fail("cannot copy the HDF5 file image");
  file.close("cannot close the HDF5 file");
  return image;
}

// Build an HDF5 file with `content` and put it at `path` atomically; throws OutputError.
void write_h5_atomic(const std::string& path, const FileContent& content) {
  // Create the temporary file first, so that an unusable path fails before the compression.
  AtomicFile file(path);
  std::vector<char> image;
  try {
    std::lock_guard<std::mutex> lock(g_hdf5_mutex);
    image = build_image(content);
  } catch (const std::exception& e) {  // Hdf5Failure, or bad_alloc from the buffers
    file.fail(e.what());
  }
  // The disk write needs no lock: every writer has its own temporary file.
  file.commit(image.data(), image.size());
}

// A group or dataset name: one non-empty link name ("/" would nest, "." names the parent).
bool valid_link_name(const std::string& name) {
  return !name.empty() && name != "." && name.find('/') == std::string::npos &&
         name.find('\0') == std::string::npos;
}

// Strings are written as C strings; an embedded NUL would silently cut them.
bool has_nul(const std::string& s) { return s.find('\0') != std::string::npos; }

std::size_t column_length(const H5Column& c) {
  return c.is_string ? c.strings.size() : c.numbers.size();
}

// Check the whole table before anything is created, so a bad table leaves no file behind.
void validate_table(const std::string& path, const std::vector<H5Group>& groups,
                    const std::vector<std::pair<std::string, std::string>>& attributes) {
  std::set<std::string> group_names;
  for (const H5Group& g : groups) {
    if (!valid_link_name(g.name)) output_fail(path, "invalid group name \"" + g.name + "\"");
    if (!group_names.insert(g.name).second) output_fail(path, "duplicate group /" + g.name);
    const std::string where = "group /" + g.name + ": ";
    std::set<std::string> column_names;
    for (const H5Column& c : g.columns) {
      if (!valid_link_name(c.name))
        output_fail(path, where + "invalid column name \"" + c.name + "\"");
      if (!column_names.insert(c.name).second)
        output_fail(path, where + "duplicate column " + c.name);
      // The other vector must be empty: data there would otherwise be dropped silently.
      if (c.is_string ? !c.numbers.empty() : !c.strings.empty()) {
        output_fail(path, where + "column " + c.name +
                              (c.is_string ? " is a string column but holds numbers"
                                           : " is a numeric column but holds strings"));
      }
      for (const std::string& v : c.strings)
        if (has_nul(v)) output_fail(path, where + "column " + c.name + " has a string with NUL");
      if (has_nul(c.units)) output_fail(path, where + "column " + c.name + ": units contain NUL");
      const H5Column& first = g.columns.front();
      if (column_length(c) != column_length(first)) {
        output_fail(path, where + "columns of different lengths (" + first.name + " has " +
                              std::to_string(column_length(first)) + " rows, " + c.name + " has " +
                              std::to_string(column_length(c)) + ")");
      }
    }
  }
  std::set<std::string> attribute_names{"format", "format_version"};
  for (const auto& [name, value] : attributes) {
    if (name.empty() || has_nul(name))
      output_fail(path, "invalid root attribute name \"" + name + "\"");
    if (name == "format" || name == "format_version")
      output_fail(path, "root attribute " + name + " is reserved");
    if (!attribute_names.insert(name).second) output_fail(path, "duplicate root attribute " + name);
    if (has_nul(value)) output_fail(path, "root attribute " + name + " contains NUL");
  }
}

// One 1-D dataset per column: float64, or variable-length UTF-8 strings.
void write_column(hid_t group, const std::string& path, const H5Column& c) {
  const std::vector<hsize_t> dims{static_cast<hsize_t>(column_length(c))};
  Dataset ds = [&] {
    if (!c.is_string)
      return write_dataset(group, path, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, dims, c.numbers.data());
    Datatype t = string_type("dataset " + path);
    std::vector<const char*> ptrs;
    ptrs.reserve(c.strings.size());
    for (const auto& v : c.strings) ptrs.push_back(v.c_str());
    return write_dataset(group, path, t.get(), t.get(), dims, ptrs.data());
  }();
  attr_string(ds.get(), "units", c.units);
}

void write_table_content(hid_t root, const std::vector<H5Group>& groups,
                         const std::vector<std::pair<std::string, std::string>>& attributes) {
  attr_string(root, "format", "dobibs-sweep-summary");
  attr_int32(root, "format_version", kSummaryFormatVersion);
  for (const auto& [name, value] : attributes) attr_string(root, name, value);
  for (const H5Group& g : groups) {
    const std::string group_path = "/" + g.name;
    Group hg = create_group(root, g.name, "group " + group_path);
    for (const H5Column& c : g.columns) write_column(hg.get(), group_path + "/" + c.name, c);
  }
}

}  // namespace

void write_trace_h5(const std::string& path, const TraceFileInfo& info, const RunResult& result,
                    const std::vector<TraceSample>& samples, bool reference_derivatives) {
  write_h5_atomic(path, [&](hid_t root) {
    write_trace_content(root, info, result, samples, reference_derivatives);
  });
}

void write_table_h5(const std::string& path, const std::vector<H5Group>& groups,
                    const std::vector<std::pair<std::string, std::string>>& attributes) {
  validate_table(path, groups, attributes);
  write_h5_atomic(path, [&](hid_t root) { write_table_content(root, groups, attributes); });
}

}  // namespace dobibs
