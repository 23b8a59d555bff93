// dobibs._core: the simulator in process, for the dobibs Python package (python/dobibs). The
// functions here are the CLI's, called on the same code: a run records into the same buffer as
// `dobibs-sim run` and its arrays and root attributes are the ones the HDF5 trace holds
// (docs/hdf5-layout.md), so a trace built in memory equals the file bit for bit. The GIL is
// released while C++ works; a Python law takes it back for each step().
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <csignal>
#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dobibs/cli/commands.hpp"
#include "dobibs/core/controller.hpp"
#include "dobibs/core/interrupt.hpp"
#include "dobibs/core/version.hpp"
#include "dobibs/io/atomic_file.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/io/h5_trace.hpp"
#include "dobibs/io/sweep.hpp"
#include "dobibs/sim/simulator.hpp"
#include "dobibs/sim/verify.hpp"
#include "dobibs/sitl/params.hpp"
#include "python_law.hpp"

namespace py = pybind11;

namespace dobibs::python {

namespace {

/// The scenario named by (kind, value): "bundled" (the paper scenario), "path" (a YAML file) or
/// "text" (a YAML document; a dict arrives as JSON, which is YAML), with `--set` overrides.
Scenario load(const std::string& kind, const std::string& value,
              const std::vector<std::string>& overrides) {
  if (kind == "bundled") return default_scenario(overrides);
  if (kind == "path") return load_scenario(value, overrides);
  if (kind != "text") throw std::invalid_argument("config kind: expected bundled, path or text");
  ConfigNode tree = load_tree_text(value, "<string>");
  for (const auto& o : overrides) apply_override(tree, o);
  return scenario_from_tree(tree);
}

/// Ctrl-C in a long call. Python's SIGINT handler only sets a flag that Python code checks, and
/// no Python code runs while C++ works without the GIL, so a run, sweep, verify or eval would
/// finish before the interrupt is seen. While one of these is alive on the main thread, SIGINT
/// sets the core's interrupt flag instead (what the CLI's handler does): the call stops at its
/// next poll, within about a second, as the CLI does (a sweep keeps its completed runs, a
/// half-written file is removed), and raises KeyboardInterrupt. Python's handler is put back
/// before the call returns. Off the main thread nothing is installed (Python delivers signals to
/// the main thread).
class SigintToCore {
 public:
  SigintToCore() {
    interrupt_flag().store(false);
    const py::module_ threading = py::module_::import("threading");
    if (!threading.attr("current_thread")().is(threading.attr("main_thread")())) return;
    struct sigaction sa {};
    sa.sa_handler = [](int) { interrupt_flag().store(true, std::memory_order_relaxed); };
    sigemptyset(&sa.sa_mask);
    installed_ = sigaction(SIGINT, &sa, &previous_) == 0;
  }
  ~SigintToCore() {
    restore();
    interrupt_flag().store(false);
  }
  SigintToCore(const SigintToCore&) = delete;
  SigintToCore& operator=(const SigintToCore&) = delete;

  /// Puts Python's handler back; raises KeyboardInterrupt if a SIGINT came meanwhile (also
  /// when the work finished before its next poll: the user asked to stop).
  void finish() {
    restore();
    if (interrupt_flag().exchange(false)) {
      PyErr_SetNone(PyExc_KeyboardInterrupt);
      throw py::error_already_set();
    }
  }

 private:
  void restore() {
    if (installed_) sigaction(SIGINT, &previous_, nullptr);
    installed_ = false;
  }
  struct sigaction previous_ {};
  bool installed_ = false;
};

/// Raises dobibs.ControllerError (python/dobibs/controller.py) with `message`.
[[noreturn]] void raise_controller_error(const std::string& message) {
  const py::object cls = py::module_::import("dobibs.controller").attr("ControllerError");
  PyErr_SetString(cls.ptr(), message.c_str());
  throw py::error_already_set();
}

/// The period a Python law's step() is handed: the sampled loop's tick, or the SITL pipeline's
/// controller interval (then measured per call).
double python_law_dt(const Scenario& s) {
  return s.sitl.enabled ? sitl::resolved_pipeline(s.sitl).controller_interval
                        : 1.0 / s.controller.rate;
}

/// The log channels a law declares; a malformed declaration is a ConfigError.
std::vector<Channel> channels_of(const py::object& law) {
  try {
    return declared_channels(law);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(e.what());
  }
}

/// Whether `obj` is a dobibs.Controller instance.
bool is_controller(const py::object& obj) {
  return py::isinstance(obj, py::module_::import("dobibs.controller").attr("Controller"));
}

std::string law_display_name(const py::object& law) {
  if (py::hasattr(law, "name") && !law.attr("name").is_none()) return py::str(law.attr("name"));
  return py::str(law.attr("__class__").attr("__name__"));
}

py::object attribute_value(const TraceAttribute::Value& v) {
  return std::visit(
      [](const auto& x) -> py::object {
        using V = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<V, std::string>)
          return py::str(x);
        else if constexpr (std::is_same_v<V, double>)
          return py::float_(x);
        else if constexpr (std::is_same_v<V, std::vector<double>>) {
          py::array_t<double> a(static_cast<py::ssize_t>(x.size()));
          std::memcpy(a.mutable_data(), x.data(), x.size() * sizeof(double));
          return a;
        } else
          return py::int_(x);
      },
      v);
}

/// The trace as the Python package's Trace is built from it: {"attrs", "datasets", "units",
/// "description", "controller_state_names"}; dataset paths without the leading '/'.
py::dict trace_dict(const TraceFileInfo& info, const RunResult& r, const TraceBuffer& buf) {
  py::dict attrs;
  for (const TraceAttribute& a : trace_root_attributes(info, r))
    attrs[py::str(a.name)] = attribute_value(a.value);
  py::dict data, units, description;
  for (const auto& s : buf.series()) {
    std::vector<py::ssize_t> shape{static_cast<py::ssize_t>(buf.size())};
    if (s.cols > 0) shape.push_back(s.cols);
    py::array_t<double> a(shape);
    if (!s.data.empty()) std::memcpy(a.mutable_data(), s.data.data(), s.data.size_bytes());
    const py::str key(std::string(s.path.substr(1)));
    data[key] = std::move(a);
    units[key] = py::str(std::string(s.units));
    description[key] = py::str(std::string(s.description));
  }
  py::dict out;
  out["attrs"] = attrs;
  out["datasets"] = data;
  out["units"] = units;
  out["description"] = description;
  out["controller_state_names"] = py::cast(info.controller_state_names);
  return out;
}

py::dict run(const std::string& kind, const std::string& value,
             const std::vector<std::string>& overrides, std::optional<std::uint64_t> seed,
             const py::object& controller, const std::string& out) {
  SigintToCore sigint;
  Scenario s = load(kind, value, overrides);
  if (seed) s.seed = *seed;
  if (!out.empty()) {
    s.output.path = out;
    try {
      check_output_path(out);
    } catch (const ConfigError& e) {
      throw ConfigError(std::string("out: ") + e.what());
    }
  }
  TraceFileInfo info;
  std::vector<Channel> channels;
  ControllerFactory factory;
  const auto error = std::make_shared<LawError>();
  if (controller.is_none()) {
    const auto law = make_controller(s.controller, s.vehicle);
    info.controller = display_name(s.controller.type);
    info.controller_state_names = law->state_names();
    channels = law->log_channels();
  } else {
    // The Python object is the law's state, advanced once per step(): it flies where the law
    // is evaluated once per tick.
    if (!s.sitl.enabled && s.controller.mode == ControllerParams::Mode::kContinuous)
      throw ConfigError(
          "controller.mode: a Python controller runs sampled (its state advances once per "
          "step()), got continuous; set controller.mode: sampled");
    if (s.sitl.enabled && s.sitl.code.enabled)
      throw ConfigError(
          "sitl.code.enabled: the authors' code wraps only their own law; set "
          "sitl.code.enabled: false to fly a Python controller in the SITL replica");
    channels = channels_of(controller);
    info.controller = law_display_name(controller);
    const double dt = python_law_dt(s);
    // Copies of the factory are made and dropped inside the run without the GIL: they share
    // one reference to the Python object, released here, under the GIL.
    const auto obj = std::make_shared<py::object>(controller);
    const bool measured = s.sitl.enabled;
    factory = [obj, channels, dt, measured, error](const ControllerParams&, const VehicleParams&) {
      py::gil_scoped_acquire gil;
      return std::unique_ptr<Controller>(
          std::make_unique<PythonLaw>(*obj, channels, dt, measured, error));
    };
  }
  info.config_yaml = dump_scenario(s);
  info.seed = s.seed;
  TraceBuffer buf(s, channels);
  RunResult r;
  {
    py::gil_scoped_release release;
    r = simulate(s, &buf, nullptr, factory);
  }
  factory = nullptr;
  if (!error->message.empty()) raise_controller_error(error->message);
  if (r.status == RunStatus::kInterrupted) sigint.finish();
  if (!out.empty()) {
    py::gil_scoped_release release;
    write_trace_h5(out, info, r, buf);
  }
  sigint.finish();
  return trace_dict(info, r, buf);
}

py::dict validate(const std::string& kind, const std::string& value,
                  const std::vector<std::string>& overrides) {
  const Scenario s = load(kind, value, overrides);
  py::dict d;
  d["name"] = s.name;
  d["controller"] = display_name(s.controller.type);
  d["controller_type"] = to_string(s.controller.type);
  d["mode"] = s.controller.mode == ControllerParams::Mode::kSampled ? "sampled" : "continuous";
  d["sitl"] = s.sitl.enabled;
  d["duration"] = s.duration;
  d["seed"] = s.seed;
  return d;
}

py::dict verify(const std::string& kind, const std::string& value,
                const std::vector<std::string>& overrides, std::optional<double> duration) {
  SigintToCore sigint;
  std::optional<Scenario> loaded;
  if (kind != "bundled") loaded = load(kind, value, overrides);
  const Scenario s = verify_setting(loaded ? &*loaded : nullptr, overrides, duration);
  std::vector<VerifyReport> reports;
  {
    py::gil_scoped_release release;
    reports = verify_error_dynamics(s);
  }
  sigint.finish();
  py::list rows;
  for (const auto& r : reports) {
    py::dict d;
    d["variant"] = r.variant;
    d["status"] = r.status;
    d["samples"] = r.samples;
    d["max_rel_residual"] = r.max_rel_residual;
    d["max_rel_residual_printed"] = r.max_rel_residual_printed;
    d["max_abs_residual"] = r.max_abs_residual;
    d["max_abs_residual_printed"] = r.max_abs_residual_printed;
    d["k_df"] = r.k_df;
    d["observed_decay_rate"] = r.observed_decay_rate;
    d["max_decay_error"] = r.max_decay_error;
    d["max_V5_dot_nominal"] = r.max_V5_dot_nominal;
    d["max_V5_increase_nominal"] = r.max_V5_increase_nominal;
    d["max_rel_V5_identity"] = r.max_rel_V5_identity;
    d["V5_jump_at_breakpoints"] = r.V5_jump_at_breakpoints;
    d["V5_nonincreasing"] = r.V5_nonincreasing;
    rows.append(d);
  }
  py::dict out;
  out["passed"] = verify_passed(reports);
  out["reports"] = rows;
  out["table"] = format_verify_reports(reports);
  return out;
}

int eval_controller(const std::string& config, const std::vector<std::string>& overrides,
                    const std::string& input, const std::string& output) {
  EvalOptions o;
  o.config = config;
  o.overrides = overrides;
  o.input = input;
  o.output = output;
  o.format = "csv";
  SigintToCore sigint;
  int rc = 0;
  {
    py::gil_scoped_release release;
    rc = cmd_eval_controller(o);
  }
  sigint.finish();
  return rc;
}

/// The sweep's law `name` (`type: python`) from `make`, a dobibs.Controller subclass or a
/// callable returning an instance: each run calls it for a fresh instance, under the GIL (a
/// sweep's Python runs take turns on it; its built-in laws' runs go on in parallel). The first
/// error of any run is kept in `first_error` (read under the GIL).
CallerLaw caller_law(const std::string& name, const py::object& make,
                     const std::shared_ptr<std::string>& first_error) {
  const std::string what = "laws['" + name + "']";
  if (!PyCallable_Check(make.ptr()))
    throw py::type_error(what +
                         ": expected a dobibs.Controller subclass or a callable returning "
                         "an instance, got " +
                         std::string(py::repr(make)));
  // One instance up front: its declaration checked before any run, its channels the traces'.
  const py::object probe = make();
  if (!is_controller(probe))
    throw py::type_error(what + ": calling it gave " + std::string(py::repr(probe)) +
                         ", not a dobibs.Controller instance");
  CallerLaw law;
  law.log_channels = channels_of(probe);
  const auto obj = std::make_shared<py::object>(make);
  const auto channels = law.log_channels;
  law.make = [obj, channels, first_error, what](const Scenario& s) -> ControllerFactory {
    const double dt = python_law_dt(s);
    const bool measured = s.sitl.enabled;
    return [obj, channels, first_error, what, dt, measured](const ControllerParams&,
                                                            const VehicleParams&) {
      py::gil_scoped_acquire gil;
      py::object instance;
      try {
        instance = (*obj)();
      } catch (py::error_already_set& e) {
        throw ConfigError(what + ": making the run's law raised " + e.what());
      }
      if (!is_controller(instance))
        throw ConfigError(what + ": calling it gave " + std::string(py::repr(instance)) +
                          ", not a dobibs.Controller instance");
      const auto error = std::make_shared<LawError>();
      error->on_error = [first_error](const LawError& e) {
        if (first_error->empty()) *first_error = e.message;
      };
      return std::unique_ptr<Controller>(
          std::make_unique<PythonLaw>(std::move(instance), channels, dt, measured, error));
    };
  };
  return law;
}

/// `dobibs-sim sweep PATH -o OUT -j JOBS -q` on the CLI's own function, without the GIL, with
/// the caller's Python laws for the sweep's `type: python` laws.
int sweep(const std::string& path, const std::vector<std::string>& overrides, int jobs,
          const std::string& out, const py::dict& laws) {
  SweepOptions o;
  o.config = path;
  o.overrides = overrides;
  o.jobs = jobs;
  o.output = out;
  o.quiet = true;
  const auto first_error = std::make_shared<std::string>();
  // Their Python objects are released at the end of this call, under the GIL.
  std::map<std::string, CallerLaw> caller;
  for (const auto& [k, v] : laws)
    caller[py::str(k)] = caller_law(py::str(k), py::reinterpret_borrow<py::object>(v), first_error);
  o.laws = &caller;
  SigintToCore sigint;
  int rc = 0;
  {
    py::gil_scoped_release release;
    rc = cmd_sweep(o, nullptr);
  }
  sigint.finish();
  if (!first_error->empty())
    py::module_::import("warnings")
        .attr("warn")(
            "a Python law failed in this sweep (its runs have status "
            "controller_error); the first error:\n" +
                *first_error,
            py::module_::import("builtins").attr("RuntimeWarning"), 2);
  return rc;
}

}  // namespace

}  // namespace dobibs::python

PYBIND11_MODULE(_core, m) {
  using namespace dobibs;
  using namespace dobibs::python;
  m.doc() = "dobibs-sim's core in process (use the dobibs package's functions, not this module)";
  py::register_exception<ConfigError>(m, "ConfigError", PyExc_ValueError);
  py::register_exception<OutputError>(m, "OutputError", PyExc_OSError);
  // Stopped by Ctrl-C where the core polls (config loading, an HDF5 write): KeyboardInterrupt.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Interrupted&) {
      PyErr_SetNone(PyExc_KeyboardInterrupt);
    }
  });
  m.def("version", [] { return std::string(version_string()); });
  m.def("run", &run, py::arg("kind"), py::arg("value"), py::arg("overrides"), py::arg("seed"),
        py::arg("controller"), py::arg("out"));
  m.def("validate", &validate);
  m.def("dump_config", [](const std::string& kind, const std::string& value,
                          const std::vector<std::string>& overrides) {
    return dump_scenario(load(kind, value, overrides));
  });
  m.def("verify", &verify);
  m.def("eval_controller", &eval_controller);
  m.def("sweep", &sweep);
}
