// The HDF5 trace of one run (layout: docs/hdf5-layout.md): the recorder that buffers exactly the
// datasets of the file, and the writer, on the shared HDF5 layer (h5_util.hpp).
#include "dobibs/io/h5_trace.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <new>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "dobibs/core/controller.hpp"
#include "dobibs/core/interrupt.hpp"
#include "dobibs/core/version.hpp"
#include "dobibs/io/record_schema.hpp"
#include "dobibs/sim/control_loop.hpp"
#include "h5_util.hpp"

namespace dobibs {

namespace {

using namespace h5;

constexpr int kFormatVersion = 1;  // dobibs-trace
// Trace datasets are stored contiguous and unfiltered, chosen by measurement
// (docs/integrator-study.md, paper scenario, 6001 samples, whole-process CPU): shuffle + deflate
// level 1 made the file only 1.24x smaller (3.34 MB against 4.14 MB) and the traced run
// ~1.7x dearer than unfiltered storage.
constexpr Storage kTraceStorage = Storage::kContiguous;
// Bytes of the file beyond the samples: attributes (config_yaml), object headers, heaps.
constexpr std::size_t kTraceMetadataBytes = std::size_t{256} << 10;

// One time series: `cols` == 0 means a 1-D dataset of N values, otherwise N x cols.
struct Series {
  std::string path;
  int cols;
  std::string units;
  std::string description;
  std::function<void(const TraceSample&, double*)> get;
};

std::size_t width(const Series& s) { return static_cast<std::size_t>(std::max(s.cols, 1)); }

void write_series(hid_t loc, const Series& s, const double* data, std::size_t rows) {
  std::vector<hsize_t> dims{static_cast<hsize_t>(rows)};
  if (s.cols > 0) dims.push_back(static_cast<hsize_t>(s.cols));
  Dataset ds =
      write_dataset(loc, s.path, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, dims, data, kTraceStorage);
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

/// A channel list's series under `group`, reading `values` of a sample (missing values: 0).
void add_channels(std::vector<Series>& out, const std::string& group,
                  const std::vector<Channel>& channels, const ControllerLog TraceSample::*values) {
  std::size_t offset = 0;
  for (const Channel& c : channels) {
    out.push_back({group + c.name, c.size == 1 ? 0 : c.size, c.unit, c.description,
                   [offset, n = c.size, values](const TraceSample& s, double* row) {
                     const ControllerLog& v = s.*values;
                     for (int k = 0; k < n; ++k)
                       row[k] = offset + static_cast<std::size_t>(k) < v.size()
                                    ? v[offset + static_cast<std::size_t>(k)]
                                    : 0.0;
                   }});
    offset += static_cast<std::size_t>(c.size);
  }
}

std::vector<Series> trace_series(bool reference_derivatives, const std::vector<Channel>& channels,
                                 const std::vector<Channel>& loop_channels, int n_rotors,
                                 const std::string& rotor_order) {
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

  const std::string rotors = " [" + rotor_order + "]";
  add("/actuators/rotor_command", n_rotors, "N", "saturated rotor thrust commands" + rotors,
      vec([](auto& s) -> auto& { return s.plant.rotor_command; }));
  add("/actuators/rotor_thrust", n_rotors, "N", "actual rotor thrusts" + rotors,
      vec([](auto& s) -> auto& { return s.plant.rotor_thrust; }));
  add("/actuators/thrust", 0, "N", "actual total thrust T along -b3",
      scalar([](auto& s) { return s.plant.thrust; }));
  add("/actuators/torque", 3, "N m", "actual body torque in B",
      vec([](auto& s) -> auto& { return s.plant.torque; }));

  add("/environment/wind", 3, "m/s", "wind velocity w in N",
      vec([](auto& s) -> auto& { return s.wind; }));
  add("/environment/disturbance", 3, "N", "true disturbance force d_f in N",
      vec([](auto& s) -> auto& { return s.plant.d_f; }));

  // The controller's own channels, exactly as the running law declares them; then the loop's
  // (what the controller saw, the estimators' internals), as the loop declares them.
  add_channels(out, "/controller/", channels, &TraceSample::log);
  add_channels(out, "/loop/", loop_channels, &TraceSample::loop_log);
  return out;
}

// Output samples of a run of `s`: t_k = k / rate for t_k <= duration, and possibly one more at
// the instant a run stops early (a reservation, not a limit).
std::size_t expected_samples(const Scenario& s) {
  const double n = std::floor(s.duration * s.output.rate + 1e-9);
  return n >= 0 && n < 1e8 ? static_cast<std::size_t>(n) + 2 : 0;
}

bool same_channels(const std::vector<Channel>& a, const std::vector<Channel>& b) {
  return std::equal(a.begin(), a.end(), b.begin(), b.end(), [](const auto& x, const auto& y) {
    return x.name == y.name && x.size == y.size;
  });
}

}  // namespace

struct TraceBuffer::Columns {
  std::vector<Channel> channels, loop_channels;
  std::vector<Series> series;
  // All series in one block from alloc_large (few page faults: h5_util.hpp): series i holds
  // `capacity` rows of width(series[i]) from offset[i], row-major.
  struct Free {
    void operator()(double* p) const { std::free(p); }
  };
  std::unique_ptr<double[], Free> block;
  std::vector<std::size_t> offset;
  std::size_t capacity = 0;

  const double* data(std::size_t i) const { return block.get() + offset[i]; }
  /// Room for `rows` rows per series, keeping the first `kept` rows of each.
  void reserve(std::size_t rows, std::size_t kept) {
    std::vector<std::size_t> at(series.size());
    std::size_t total = 0;
    for (std::size_t i = 0; i < series.size(); ++i) {
      at[i] = total;
      total += rows * width(series[i]);
    }
    std::unique_ptr<double[], Free> b(static_cast<double*>(alloc_large(total * sizeof(double))));
    if (!b && total > 0) throw std::bad_alloc();
    for (std::size_t i = 0; i < series.size() && kept > 0; ++i)
      std::copy_n(data(i), kept * width(series[i]), b.get() + at[i]);
    block = std::move(b);
    offset = std::move(at);
    capacity = rows;
  }
};

TraceBuffer::TraceBuffer(const Scenario& s)
    : TraceBuffer(s, make_controller(s.controller, s.vehicle)->log_channels()) {}

TraceBuffer::TraceBuffer(const Scenario& s, std::vector<Channel> channels)
    : columns_(std::make_unique<Columns>()) {
  columns_->channels = std::move(channels);
  columns_->loop_channels = loop_channels(s);
  // The rotor columns: one per rotor of a vehicle with geometry and rotor dynamics, else the
  // paper's four (zeros with ideal actuators).
  int n_rotors = 4;
  std::string order = "rotor 0 front-right, 1 rear-left, 2 front-left, 3 rear-right";
  if (s.vehicle.geometry && s.actuator.model == ActuatorParams::Model::kRotors) {
    n_rotors = resolve_vehicle(s).rotor_count();
    order = s.vehicle.rotors.empty() ? std::string("rotor i of vehicle.layout ") +
                                           to_string(s.vehicle.layout) + " (docs/vehicles.md)"
                                     : "rotor i of vehicle.rotors";
  }
  columns_->series = trace_series(s.output.reference_derivatives, columns_->channels,
                                  columns_->loop_channels, n_rotors, order);
  columns_->reserve(std::max<std::size_t>(expected_samples(s), 1), 0);
}

std::vector<TraceBuffer::SeriesView> TraceBuffer::series() const {
  std::vector<SeriesView> out;
  const Columns& c = *columns_;
  for (std::size_t i = 0; i < c.series.size(); ++i) {
    const Series& se = c.series[i];
    out.push_back({se.path, se.cols, se.units, se.description, {c.data(i), rows_ * width(se)}});
  }
  return out;
}

TraceBuffer::~TraceBuffer() = default;

void TraceBuffer::on_sample(const TraceSample& s) {
  Columns& c = *columns_;
  if (rows_ == c.capacity) c.reserve(2 * c.capacity, rows_);  // more samples than expected
  for (std::size_t i = 0; i < c.series.size(); ++i)
    c.series[i].get(s, c.block.get() + c.offset[i] + rows_ * width(c.series[i]));
  ++rows_;
}

namespace {

// One schema field (io/record_schema.hpp) as a root attribute: counts as int64, reals as float64.
template <class T>
void add_field(std::vector<TraceAttribute>& out, const Field<T>& f, const T& record) {
  if (!f.trace_name) return;
  if (f.kind == Field<T>::Kind::kCount)
    out.push_back({f.trace_name, static_cast<std::int64_t>(f.get(record))});
  else
    out.push_back({f.trace_name, f.get(record)});
}

void write_root_attributes(hid_t root, const TraceFileInfo& info, const RunResult& r) {
  for (const TraceAttribute& a : trace_root_attributes(info, r)) {
    std::visit(
        [&](const auto& v) {
          using V = std::decay_t<decltype(v)>;
          if constexpr (std::is_same_v<V, std::string>)
            attr_string(root, a.name, v);
          else if constexpr (std::is_same_v<V, std::int32_t>)
            attr_int32(root, a.name, v);
          else if constexpr (std::is_same_v<V, std::int64_t>)
            attr_int64(root, a.name, v);
          else if constexpr (std::is_same_v<V, std::uint64_t>)
            attr_uint64(root, a.name, v);
          else if constexpr (std::is_same_v<V, double>)
            attr_double(root, a.name, v);
          else
            attr_doubles(root, a.name, v);
        },
        a.value);
  }
}

void write_trace_content(hid_t root, const TraceFileInfo& info, const RunResult& result,
                         const TraceBuffer::Columns& columns, std::size_t rows) {
  write_root_attributes(root, info, result);
  for (const char* name :
       {"state", "reference", "command", "actuators", "environment", "controller", "loop"}) {
    if (std::string(name) == "loop" && columns.loop_channels.empty()) continue;
    Group g = create_group(root, name, std::string("group /") + name);
    if (std::string(name) == "controller")
      attr_strings(g.get(), "controller_state_names", info.controller_state_names);
  }
  for (std::size_t i = 0; i < columns.series.size(); ++i) {
    check_interrupt("building the HDF5 trace");
    write_series(root, columns.series[i], columns.data(i), rows);
  }
}

}  // namespace

std::vector<TraceAttribute> trace_root_attributes(const TraceFileInfo& info, const RunResult& r) {
  std::vector<TraceAttribute> out;
  out.push_back({"format", std::string("dobibs-trace")});
  out.push_back({"format_version", std::int32_t{kFormatVersion}});
  out.push_back({"code_version", std::string(version_string())});
  out.push_back({"config_yaml", info.config_yaml});
  out.push_back({"seed", info.seed});
  out.push_back({"controller", info.controller});
  out.push_back({"status", std::string(to_string(r.status))});
  out.push_back({"reason", r.reason});
  out.push_back({"t_end", r.t_end});
  for (const auto& f : solver_fields()) add_field(out, f, r.stats);
  out.push_back({"controller_ticks", std::int64_t{r.controller_ticks}});
  for (const auto& f : metric_fields()) add_field(out, f, r.metrics);
  const Vec3& axis = r.metrics.rmse_axis;
  // rmse_x, _y, _z as one attribute
  out.push_back({"rmse_axis", std::vector<double>{axis.x(), axis.y(), axis.z()}});
  return out;
}

void write_trace_h5(const std::string& path, const TraceFileInfo& info, const RunResult& result,
                    const TraceBuffer& trace) {
  // The buffer was laid out for the controller's declared channels; the run must have logged
  // exactly those.
  if (!same_channels(trace.columns().channels, result.controller_channels))
    output_fail(path, "the trace buffer's controller channels are not the run's");
  std::size_t bytes = kTraceMetadataBytes + info.config_yaml.size();
  for (const auto& se : trace.columns().series) bytes += trace.size() * width(se) * sizeof(double);
  write_h5_atomic(
      path,
      [&](hid_t root) { write_trace_content(root, info, result, trace.columns(), trace.size()); },
      bytes);
}

}  // namespace dobibs
