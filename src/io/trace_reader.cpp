#include "dobibs/io/trace_reader.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "dobibs/io/config.hpp"
#include "h5_util.hpp"

namespace dobibs {

namespace {

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// The root's format attribute says this is one of our traces (h5::fail otherwise).
void require_trace_format(hid_t file) {
  if (!h5::exists(file, "/")) h5::fail("no root group");
  const h5::Group root(H5Gopen2(file, "/", H5P_DEFAULT), "cannot open the root group");
  if (H5Aexists(root.get(), "format") <= 0)
    h5::fail("no attribute 'format' (not a dobibs-sim trace?)");
  const auto format = h5::read_attr_strings(root.get(), "format");
  if (format.empty() || format[0] != "dobibs-trace")
    h5::fail("format is '" + (format.empty() ? std::string() : format[0]) +
             "', expected dobibs-trace");
}

}  // namespace

TraceStates read_trace_states(const std::string& path, const std::vector<double>& times) {
  TraceStates out;
  h5::read_h5(path, [&](hid_t file) {
    require_trace_format(file);
    const h5::Group root(H5Gopen2(file, "/", H5P_DEFAULT), "cannot open the root group");
    out.config_yaml = h5::read_attr_strings(root.get(), "config_yaml").at(0);
    if (!h5::exists(file, "/controller")) h5::fail("no group /controller");
    const h5::Group controller(H5Gopen2(file, "/controller", H5P_DEFAULT),
                               "cannot open /controller");
    const auto state_names = h5::read_attr_strings(controller.get(), "controller_state_names");

    const h5::Array2 time = h5::read_series(file, "/time");
    if (time.values.empty()) h5::fail("the trace has no samples");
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
    std::map<std::string, h5::Array2> data;
    for (const auto& s : sources) {
      if (!data.count(s.dataset)) data.emplace(s.dataset, h5::read_series(file, s.dataset));
      const h5::Array2& d = data.at(s.dataset);
      if (d.rows != time.rows || s.index >= d.columns)
        h5::fail(s.dataset + ": expected " + std::to_string(time.rows) + " samples with a column " +
                 std::to_string(s.index));
    }
    out.columns.push_back("t");
    for (const auto& s : sources) out.columns.push_back(s.column);
    const double t0 = time.values.front(), t1 = time.values.back();
    for (double t : times) {
      if (!(t >= t0 && t <= t1))
        throw ConfigError(path + ": --times: " + fmt(t) + " s is outside the trace's samples [" +
                          fmt(t0) + ", " + fmt(t1) + "] s");
      // The last sample at or before t.
      const size_t i =
          static_cast<size_t>(std::upper_bound(time.values.begin(), time.values.end(), t) -
                              time.values.begin()) -
          1;
      std::vector<double> row = {time.values[i]};
      for (const auto& s : sources) {
        const h5::Array2& d = data.at(s.dataset);
        row.push_back(d.values[i * d.columns + s.index]);
      }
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
      if (h5::read_attr_strings(root.get(), "config_yaml").at(0) != want.config_yaml)
        why = "written for another configuration (config_yaml differs)";
      else if (h5::read_attr_uint64(root.get(), "seed") != want.seed)
        why = "written for another seed";
      else if (h5::read_attr_strings(root.get(), "status").at(0) != want.status)
        why = "its status differs from the run record's";
      else if (const double t = h5::read_attr_double(root.get(), "t_end");
               !(t == want.t_end || (std::isnan(t) && std::isnan(want.t_end))))
        why = "its t_end differs from the run record's";
      else if (h5::read_series(file, "/time").rows == 0)
        why = "it has no samples";
    });
    return why;
  } catch (const std::exception& e) {
    return e.what();
  }
}

}  // namespace dobibs
