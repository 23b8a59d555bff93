#include "dobibs/io/trace_reader.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>

#include "dobibs/io/config.hpp"

namespace dobibs {

namespace {

/// An HDF5 handle closed on scope exit.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw ConfigError(path + ": " + what);
}

/// Variable-length string attribute(s) of an object: a scalar gives one string.
std::vector<std::string> read_string_attribute(hid_t obj, const char* name, const std::string& path) {
  if (H5Aexists(obj, name) <= 0) fail(path, std::string("no attribute '") + name + "' (not a dobibs-sim trace?)");
  Handle a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  Handle space(H5Aget_space(a.get()), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  std::vector<char*> buf(static_cast<size_t>(std::max<hssize_t>(n, 0)), nullptr);
  std::vector<std::string> out;
  if (n > 0) {
    if (H5Aread(a.get(), t.get(), buf.data()) < 0) fail(path, std::string("cannot read attribute '") + name + "'");
    for (char* s : buf) out.emplace_back(s ? s : "");
    H5Dvlen_reclaim(t.get(), space.get(), H5P_DEFAULT, buf.data());
  }
  return out;
}

/// A float64 dataset: its values row-major and its column count (1 for a vector).
struct Series {
  std::vector<double> values;
  size_t columns = 1;
};

Series read_series(hid_t file, const std::string& name, const std::string& path) {
  if (H5Lexists(file, name.c_str(), H5P_DEFAULT) <= 0) fail(path, "no dataset " + name);
  Handle d(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.ok()) fail(path, "cannot open dataset " + name);
  Handle space(H5Dget_space(d.get()), H5Sclose);
  hsize_t dims[2] = {0, 1};
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 1 || rank > 2) fail(path, name + ": expected a 1- or 2-dimensional dataset");
  H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  Series s;
  s.columns = rank == 2 ? dims[1] : 1;
  s.values.resize(dims[0] * s.columns);
  if (!s.values.empty() &&
      H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.values.data()) < 0)
    fail(path, "cannot read dataset " + name);
  return s;
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

TraceStates read_trace_states(const std::string& path, const std::vector<double>& times) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) fail(path, "no such file");
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // our messages, not HDF5's stack dump
  if (H5Fis_hdf5(path.c_str()) <= 0) fail(path, "not an HDF5 file (expected a dobibs-sim trace)");
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) fail(path, "cannot open");
  Handle root(H5Gopen2(file.get(), "/", H5P_DEFAULT), H5Gclose);
  const auto format = read_string_attribute(root.get(), "format", path);
  if (format.empty() || format[0] != "dobibs-trace")
    fail(path, "format is '" + (format.empty() ? std::string() : format[0]) + "', expected dobibs-trace");
  TraceStates out;
  out.config_yaml = read_string_attribute(root.get(), "config_yaml", path).at(0);
  Handle controller(H5Gopen2(file.get(), "/controller", H5P_DEFAULT), H5Gclose);
  if (!controller.ok()) fail(path, "no group /controller");
  const auto state_names = read_string_attribute(controller.get(), "controller_state_names", path);

  const Series time = read_series(file.get(), "/time", path);
  if (time.values.empty()) fail(path, "the trace has no samples");
  // The columns eval-controller reads, each from a dataset and a column of it.
  struct Source {
    std::string column, dataset;
    size_t index;
  };
  std::vector<Source> sources;
  const char* ax[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) sources.push_back({std::string("p_") + ax[k], "/state/position", size_t(k)});
  for (int k = 0; k < 3; ++k) sources.push_back({std::string("v_") + ax[k], "/state/velocity", size_t(k)});
  const char* q[4] = {"w", "x", "y", "z"};
  for (int k = 0; k < 4; ++k) sources.push_back({std::string("q_") + q[k], "/state/quaternion", size_t(k)});
  for (int k = 0; k < 3; ++k) sources.push_back({std::string("omega_") + ax[k], "/state/body_rate", size_t(k)});
  // A state name "delta1_x" is column x of /controller/delta1; "u" is the vector /controller/u.
  for (const auto& n : state_names) {
    const auto us = n.rfind('_');
    const std::string base = us == std::string::npos ? "" : n.substr(0, us);
    const std::string axis = us == std::string::npos ? "" : n.substr(us + 1);
    const auto a = std::find(std::begin(ax), std::end(ax), axis);
    if (!base.empty() && a != std::end(ax) &&
        H5Lexists(file.get(), ("/controller/" + base).c_str(), H5P_DEFAULT) > 0)
      sources.push_back({n, "/controller/" + base, size_t(a - std::begin(ax))});
    else
      sources.push_back({n, "/controller/" + n, 0});
  }
  std::map<std::string, Series> data;
  for (const auto& s : sources) {
    if (!data.count(s.dataset)) data.emplace(s.dataset, read_series(file.get(), s.dataset, path));
    const Series& d = data.at(s.dataset);
    if (d.values.size() != time.values.size() * d.columns || s.index >= d.columns)
      fail(path, s.dataset + ": expected " + std::to_string(time.values.size()) + " samples with a column " +
                     std::to_string(s.index));
  }
  out.columns.push_back("t");
  for (const auto& s : sources) out.columns.push_back(s.column);
  const double t0 = time.values.front(), t1 = time.values.back();
  for (double t : times) {
    if (!(t >= t0 && t <= t1))
      fail(path, "--times: " + fmt(t) + " s is outside the trace's samples [" + fmt(t0) + ", " + fmt(t1) + "] s");
    // The last sample at or before t.
    const size_t i = static_cast<size_t>(std::upper_bound(time.values.begin(), time.values.end(), t) -
                                         time.values.begin()) - 1;
    std::vector<double> row = {time.values[i]};
    for (const auto& s : sources) {
      const Series& d = data.at(s.dataset);
      row.push_back(d.values[i * d.columns + s.index]);
    }
    out.rows.push_back(std::move(row));
  }
  return out;
}

}  // namespace dobibs
