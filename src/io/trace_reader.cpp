#include "dobibs/io/trace_reader.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numeric>

#include "dobibs/core/interrupt.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/io/input_file.hpp"
#include "h5_util.hpp"

namespace dobibs {

namespace {

// Limits on what a trace may hold for eval-controller (docs/configuration.md, "Limits on
// input"): the stored scenario is a config like any other (1 MiB), the controller's state
// names are a few identifiers.
constexpr std::size_t kMaxStateNames = 256;
constexpr std::size_t kMaxStateNameBytes = 64;
constexpr hsize_t kTimeBlock = 65536;  // /time is scanned in blocks of this many samples

/// The shortest decimal text that reads back to v (0.2, not 0.20000000000000001).
std::string fmt(double v) {
  char buf[32];
  for (int precision = 15; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v || !std::isfinite(v)) break;
  }
  return buf;
}

/// The root's format attribute says this is one of our traces (h5::fail otherwise).
void require_trace_format(hid_t file) {
  if (!h5::exists(file, "/")) h5::fail("no root group");
  const h5::Group root(H5Gopen2(file, "/", H5P_DEFAULT), "cannot open the root group");
  if (H5Aexists(root.get(), "format") <= 0)
    h5::fail("no attribute 'format' (not a dobibs-sim trace?)");
  const auto format = h5::read_attr_strings(root.get(), "format");
  if (format.size() != 1 || format[0] != "dobibs-trace")
    h5::fail("format is '" + visible_text(format.empty() ? std::string() : format[0]) +
             "', expected dobibs-trace");
}

/// A string attribute that must hold exactly one string.
std::string one_string(hid_t obj, const std::string& name) {
  auto v = h5::read_attr_strings(obj, name);
  if (v.size() != 1)
    h5::fail("attribute '" + name + "': expected one string, got " + std::to_string(v.size()));
  return std::move(v[0]);
}

/// A float dataset's shape (rows, columns; 1 column for rank 1), h5::fail naming it otherwise.
struct Shape {
  hsize_t rows = 0, columns = 1;
  int rank = 1;
};
Shape float_shape(hid_t loc, const std::string& path) {
  if (!h5::exists(loc, path)) h5::fail("no dataset " + path);
  if (H5Oexists_by_name(loc, path.c_str(), H5P_DEFAULT) <= 0) h5::fail("no dataset " + path);
  H5O_info_t info;
  h5::check(H5Oget_info_by_name(loc, path.c_str(), &info, H5P_DEFAULT), "cannot inspect " + path);
  if (info.type != H5O_TYPE_DATASET) h5::fail(path + ": expected a dataset, got a group");
  const h5::Dataset d(H5Dopen2(loc, path.c_str(), H5P_DEFAULT), "cannot open dataset " + path);
  const h5::Datatype type(H5Dget_type(d.get()), "dataset " + path + ": type");
  if (H5Tget_class(type.get()) != H5T_FLOAT)
    h5::fail(path + ": expected floating-point numbers (float64)");
  const h5::Space space(H5Dget_space(d.get()), "dataset " + path + ": dataspace");
  Shape s;
  s.rank = H5Sget_simple_extent_ndims(space.get());
  if (s.rank < 1 || s.rank > 2)
    h5::fail(path + ": expected a 1- or 2-dimensional dataset, got rank " + std::to_string(s.rank));
  hsize_t dims[2] = {0, 1};
  h5::check(H5Sget_simple_extent_dims(space.get(), dims, nullptr), "dataset " + path + ": shape");
  s.rows = dims[0];
  s.columns = s.rank == 2 ? dims[1] : 1;
  return s;
}

std::string shape_text(const Shape& s) {
  char buf[64];
  if (s.rank == 1)
    std::snprintf(buf, sizeof buf, "(%llu,)", static_cast<unsigned long long>(s.rows));
  else
    std::snprintf(buf, sizeof buf, "(%llu, %llu)", static_cast<unsigned long long>(s.rows),
                  static_cast<unsigned long long>(s.columns));
  return buf;
}

/// Rows [first, first + count) of a float dataset of `columns` columns, row-major.
std::vector<double> read_rows(hid_t loc, const std::string& path, hsize_t first, hsize_t count,
                              hsize_t columns, int rank) {
  const h5::Dataset d(H5Dopen2(loc, path.c_str(), H5P_DEFAULT), "cannot open dataset " + path);
  const h5::Space file_space(H5Dget_space(d.get()), "dataset " + path + ": dataspace");
  const hsize_t start[2] = {first, 0}, n[2] = {count, columns};
  h5::check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, n, nullptr),
            "dataset " + path + ": selection");
  const h5::Space mem(H5Screate_simple(rank, n, nullptr), "dataset " + path + ": memory space");
  std::vector<double> out(static_cast<std::size_t>(count * columns));
  h5::check(
      H5Dread(d.get(), H5T_NATIVE_DOUBLE, mem.get(), file_space.get(), H5P_DEFAULT, out.data()),
      "cannot read dataset " + path);
  return out;
}

}  // namespace

TraceStates read_trace_states(const std::string& path, const std::vector<double>& times) {
  TraceStates out;
  h5::read_h5(path, [&](hid_t file) {
    require_trace_format(file);
    const h5::Group root(H5Gopen2(file, "/", H5P_DEFAULT), "cannot open the root group");
    out.config_yaml = one_string(root.get(), "config_yaml");
    if (out.config_yaml.size() > kMaxConfigBytes)
      h5::fail("attribute 'config_yaml' (the run's scenario): too large: " +
               std::to_string(out.config_yaml.size()) + " bytes, the limit of a config is " +
               byte_limit_text(kMaxConfigBytes));
    if (!h5::exists(file, "/controller")) h5::fail("no group /controller");
    const h5::Group controller(H5Gopen2(file, "/controller", H5P_DEFAULT),
                               "cannot open /controller");
    const auto state_names = h5::read_attr_strings(controller.get(), "controller_state_names");
    if (state_names.size() > kMaxStateNames)
      h5::fail("/controller: attribute 'controller_state_names': more than " +
               std::to_string(kMaxStateNames) + " names (limit)");
    for (const auto& n : state_names)
      if (n.empty() || n.size() > kMaxStateNameBytes ||
          !std::all_of(n.begin(), n.end(), [](char c) {
            return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                   c == '_';
          }))
        h5::fail("/controller: attribute 'controller_state_names': expected names of 1 to " +
                 std::to_string(kMaxStateNameBytes) + " letters, digits and '_', got '" +
                 visible_text(n.substr(0, 80)) + "'");

    // /time: one sample time per row, finite and strictly increasing. It is scanned in blocks,
    // so the memory used does not grow with the trace; each requested time finds the last
    // sample at or before it on the way.
    const Shape ts = float_shape(file, "/time");
    if (ts.rank != 1 && ts.columns != 1)
      h5::fail("/time: expected one sample time per row, shape (N,), got " + shape_text(ts));
    const hsize_t N = ts.rows;
    if (N == 0) h5::fail("the trace has no samples");
    // The columns eval-controller reads, each from a dataset and a column of it.
    struct Source {
      std::string column, dataset;
      size_t index;
    };
    std::vector<Source> sources;
    const char* ax[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k)
      sources.push_back({std::string("p_") + ax[k], "/state/position", size_t(k)});
    for (int k = 0; k < 3; ++k)
      sources.push_back({std::string("v_") + ax[k], "/state/velocity", size_t(k)});
    const char* q[4] = {"w", "x", "y", "z"};
    for (int k = 0; k < 4; ++k)
      sources.push_back({std::string("q_") + q[k], "/state/quaternion", size_t(k)});
    for (int k = 0; k < 3; ++k)
      sources.push_back({std::string("omega_") + ax[k], "/state/body_rate", size_t(k)});
    // A state name "delta1_x" is column x of /controller/delta1; "u" is the vector /controller/u.
    for (const auto& n : state_names) {
      const auto us = n.rfind('_');
      const std::string base = us == std::string::npos ? "" : n.substr(0, us);
      const std::string axis = us == std::string::npos ? "" : n.substr(us + 1);
      const auto a = std::find(std::begin(ax), std::end(ax), axis);
      if (!base.empty() && a != std::end(ax) && h5::exists(file, "/controller/" + base))
        sources.push_back({n, "/controller/" + base, size_t(a - std::begin(ax))});
      else
        sources.push_back({n, "/controller/" + n, 0});
    }
    // Every dataset read must have one row per sample and the columns the layout gives it
    // (docs/hdf5-layout.md): a mismatch would index another row's values or past the data.
    const std::map<std::string, hsize_t> layout = {{"/state/position", 3},
                                                   {"/state/velocity", 3},
                                                   {"/state/quaternion", 4},
                                                   {"/state/body_rate", 3}};
    std::map<std::string, Shape> shapes;
    for (const auto& s : sources) {
      if (!shapes.count(s.dataset)) shapes.emplace(s.dataset, float_shape(file, s.dataset));
      const Shape& sh = shapes.at(s.dataset);
      const auto lay = layout.find(s.dataset);
      const bool columns_ok =
          lay != layout.end() ? sh.rank == 2 && sh.columns == lay->second : s.index < sh.columns;
      if (sh.rows != N || !columns_ok)
        h5::fail(s.dataset + ": expected one row per sample of /time, shape (" + std::to_string(N) +
                 ", " +
                 (lay != layout.end() ? std::to_string(lay->second)
                                      : "at least " + std::to_string(s.index + 1)) +
                 "), got " + shape_text(sh));
    }
    std::vector<std::size_t> order(times.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return times[a] < times[b]; });
    std::vector<hsize_t> index(times.size());
    std::size_t next = 0;    // the next requested time (in `order`) to place
    std::size_t before = 0;  // requested times before the first sample
    double t_first = 0.0, t_prev = 0.0;
    for (hsize_t first = 0; first < N; first += kTimeBlock) {
      check_interrupt("reading the trace's sample times (eval-controller)");
      const hsize_t count = std::min(kTimeBlock, N - first);
      const std::vector<double> block = read_rows(file, "/time", first, count, 1, ts.rank);
      for (hsize_t k = 0; k < count; ++k) {
        const hsize_t i = first + k;
        const double t = block[static_cast<std::size_t>(k)];
        if (!std::isfinite(t))
          h5::fail("/time: sample " + std::to_string(i) + " is " + fmt(t) +
                   ": expected finite sample times");
        if (i == 0) {
          t_first = t;
        } else if (!(t > t_prev)) {
          h5::fail("/time: not strictly increasing: sample " + std::to_string(i) + " is at " +
                   fmt(t) + " s, after " + fmt(t_prev) + " s at sample " + std::to_string(i - 1) +
                   " (expected one sample per time, in order)");
        }
        // Requested times before this sample belong to the previous one (none before the
        // first: reported below, with the span of the whole axis).
        while (next < order.size() && times[order[next]] < t) {
          if (i == 0) {
            ++before;
            ++next;
            continue;
          }
          index[order[next++]] = i - 1;
        }
        t_prev = t;
      }
    }
    while (next < order.size() && times[order[next]] <= t_prev) index[order[next++]] = N - 1;
    const auto outside = [&](double t, const char* where) {
      throw ConfigError(path + ": --times: " + fmt(t) + " s is outside the trace's samples [" +
                        fmt(t_first) + ", " + fmt(t_prev) + "] s (" + where + ")");
    };
    if (before > 0) outside(times[order[0]], "before the first sample");
    if (next < order.size()) outside(times[order[next]], "after the last sample");

    out.columns.push_back("t");
    for (const auto& s : sources) out.columns.push_back(s.column);
    // Only the rows asked for are read, one row of each dataset per requested time.
    std::map<std::pair<std::string, hsize_t>, std::vector<double>> rows;
    for (const hsize_t i : index)
      for (const auto& s : sources) {
        const auto key = std::make_pair(s.dataset, i);
        if (!rows.count(key)) {
          const Shape& sh = shapes.at(s.dataset);
          rows.emplace(key, read_rows(file, s.dataset, i, 1, sh.columns, sh.rank));
        }
      }
    for (std::size_t r = 0; r < times.size(); ++r) {
      const hsize_t i = index[r];
      std::vector<double> row = {read_rows(file, "/time", i, 1, 1, ts.rank)[0]};
      for (const auto& s : sources) row.push_back(rows.at({s.dataset, i})[s.index]);
      out.rows.push_back(std::move(row));
    }
  });
  return out;
}

std::string trace_mismatch(const std::string& path, const TraceExpectation& want) {
  try {
    std::string why;
    h5::read_h5(path, [&](hid_t file) {
      require_trace_format(file);
      const h5::Group root(H5Gopen2(file, "/", H5P_DEFAULT), "cannot open the root group");
      if (one_string(root.get(), "config_yaml") != want.config_yaml)
        why = "written for another configuration (config_yaml differs)";
      else if (h5::read_attr_uint64(root.get(), "seed") != want.seed)
        why = "written for another seed";
      else if (one_string(root.get(), "status") != want.status)
        why = "its status differs from the run record's";
      else if (const double t = h5::read_attr_double(root.get(), "t_end");
               !(t == want.t_end || (std::isnan(t) && std::isnan(want.t_end))))
        why = "its t_end differs from the run record's";
      else if (float_shape(file, "/time").rows == 0)
        why = "it has no samples";
    });
    return why;
  } catch (const std::exception& e) {
    return e.what();
  }
}

}  // namespace dobibs
